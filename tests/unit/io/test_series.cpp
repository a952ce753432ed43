#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "lbdem/io/series.hpp"
#include "temp_dir.hpp"

namespace lbdem::io {
namespace {

using test::read_text;
using test::TempDir;

TEST(PvdSeries, CollectionRoundTrip) {
  TempDir dir("pvd");
  PvdSeries pvd(dir / "run.pvd");
  const double t1 = 1.0 / 3.0, t2 = 2.5e-7 + 1e-23;
  pvd.add(0.0, 0, "fluid_000000.vti");
  pvd.add(0.0, 1, "particles_000000.vtp");
  pvd.add(t1, 0, "fluid_000001.vti");
  pvd.add(t2, 1, "a&b<\"c\">.vtp");
  pvd.write();
  EXPECT_EQ(pvd.size(), 4u);
  EXPECT_EQ(dir.temporaries(), 0);
  const std::string xml = read_text(dir / "run.pvd");
  EXPECT_NE(xml.find("<VTKFile type=\"Collection\" version=\"0.1\""), std::string::npos);
  EXPECT_NE(xml.find("<Collection>"), std::string::npos);
  EXPECT_NE(xml.find("</Collection>"), std::string::npos);

  const std::regex ds(
      "<DataSet timestep=\"([^\"]*)\" group=\"\" part=\"([0-9]+)\" file=\"([^\"]*)\"/>");
  std::vector<std::smatch> m;
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), ds); it != std::sregex_iterator();
       ++it) {
    m.push_back(*it);
  }
  ASSERT_EQ(m.size(), 4u);
  EXPECT_EQ(std::strtod(m[2][1].str().c_str(), nullptr), t1);  // full precision
  EXPECT_EQ(std::strtod(m[3][1].str().c_str(), nullptr), t2);
  EXPECT_EQ(m[1][2].str(), "1");
  EXPECT_EQ(m[1][3].str(), "particles_000000.vtp");
  EXPECT_EQ(m[3][3].str(), "a&amp;b&lt;&quot;c&quot;&gt;.vtp");

  pvd.add(1.0, 0, "fluid_000002.vti");  // rewrite grows the file, stays well formed
  pvd.write();
  const std::string xml2 = read_text(dir / "run.pvd");
  EXPECT_NE(xml2.find("fluid_000002.vti"), std::string::npos);
  EXPECT_NE(xml2.find("</VTKFile>"), std::string::npos);
}

TEST(CsvSeries, RoundTripExact) {
  TempDir dir("csv");
  CsvSeries csv(dir / "series.csv");
  const std::vector<double> ts = {0.0, 1.0 / 3.0, 1e-300, -2.0 / 7.0e10};
  for (const double t : ts) {
    csv.add({{"time", t}, {"mass", 1.0 + t}, {"dp, Pa", std::sqrt(2.0) * t}});
  }
  csv.write();
  EXPECT_EQ(csv.rows(), ts.size());
  EXPECT_EQ(dir.temporaries(), 0);
  std::istringstream in(read_text(dir / "series.csv"));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "time,mass,\"dp, Pa\"");
  for (const double t : ts) {
    ASSERT_TRUE(std::getline(in, line));
    std::istringstream row(line);
    std::string cell;
    std::vector<double> v;
    while (std::getline(row, cell, ',')) v.push_back(std::strtod(cell.c_str(), nullptr));
    ASSERT_EQ(v.size(), 3u) << line;
    EXPECT_EQ(v[0], t);
    EXPECT_EQ(v[1], 1.0 + t);
    EXPECT_EQ(v[2], std::sqrt(2.0) * t);
  }
  EXPECT_FALSE(std::getline(in, line));
}

TEST(CsvSeries, ChangedColumnsAreRefused) {
  TempDir dir("csvbad");
  CsvSeries csv(dir / "series.csv");
  csv.add({{"time", 0.0}, {"mass", 1.0}});
  EXPECT_THROW(csv.add({{"time", 1.0}}), std::runtime_error);
  EXPECT_THROW(csv.add({{"mass", 1.0}, {"time", 1.0}}), std::runtime_error);
  try {
    csv.add({{"time", 1.0}, {"energy", 1.0}});
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("energy"), std::string::npos) << e.what();
  }
  EXPECT_EQ(csv.rows(), 1u);
  csv.add({{"time", 1.0}, {"mass", 2.0}});
  csv.write();
  EXPECT_EQ(read_text(dir / "series.csv"), "time,mass\n0,1\n1,2\n");
}

TEST(CsvSeries, NonFiniteValuesAreWritten) {
  TempDir dir("csvnan");
  CsvSeries csv(dir / "series.csv");
  csv.add({{"a", std::nan("")}, {"b", INFINITY}, {"c", -INFINITY}});
  csv.write();
  EXPECT_EQ(read_text(dir / "series.csv"), "a,b,c\nnan,inf,-inf\n");
}

}  // namespace
}  // namespace lbdem::io
