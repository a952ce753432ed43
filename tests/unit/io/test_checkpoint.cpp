// HDF5 checkpoints (io/checkpoint.hpp): a State survives the file bit for bit (every entry
// type, edge values), and a file that cannot be trusted is refused with its name and the reason:
// truncated, corrupt data, another format version, a missing entry. A failed write keeps the
// previous checkpoint.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "lbdem/io/checkpoint.hpp"
#include "lbdem/io/series.hpp"
#include "temp_dir.hpp"

namespace lbdem::io {
namespace {

using test::TempDir;

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

State sample_state() {
  State s;
  const double dmin = std::numeric_limits<double>::denorm_min();
  s.put("doubles/edge",
        std::vector<double>{0.0, -0.0, dmin, -dmin, 1e-310, 2.2250738585072009e-308, 1e308, -1e308,
                            std::numeric_limits<double>::max(),
                            std::numeric_limits<double>::infinity(),
                            -std::numeric_limits<double>::infinity(), 0.1, 1.0 / 3.0, -7.5});
  s.put("doubles/empty", std::vector<double>{});
  s.put_scalar("loop/time", 0.30000000000000004);
  s.put("ints/i64", std::vector<std::int64_t>{0, -1, std::numeric_limits<std::int64_t>::min(),
                                              std::numeric_limits<std::int64_t>::max(), 42});
  s.put("ints/u64", std::vector<std::uint64_t>{0, 1, std::numeric_limits<std::uint64_t>::max(),
                                               0x8000000000000000ULL});
  s.put("ints/i32", std::vector<std::int32_t>{std::numeric_limits<std::int32_t>::min(), -1, 0,
                                              std::numeric_limits<std::int32_t>::max()});
  s.put("ints/u8", std::vector<std::uint8_t>{0, 1, 127, 128, 255});
  s.put("ints/u8_empty", std::vector<std::uint8_t>{});
  s.put("text/strings",
        std::vector<std::string>{"", "fluid_000001.vti", "ε_min, \"quoted\"\nnewline", "γ"});
  s.put_string("meta/deck", "[simulation]\ndimension = 3\n");
  s.put("a/deeply/nested/name", std::vector<std::int64_t>{7});
  return s;
}

TEST(Checkpoint, RoundTripIsBitwiseForEveryEntryType) {
  TempDir dir("ckpt_roundtrip");
  const State in = sample_state();
  write_checkpoint(dir / "checkpoint.h5", in);
  EXPECT_FALSE(std::filesystem::exists(dir / "checkpoint.h5.tmp"));
  const State out = read_checkpoint(dir / "checkpoint.h5");
  ASSERT_EQ(out.entries().size(), in.entries().size());
  for (const auto& [name, entry] : in.entries()) {
    ASSERT_TRUE(out.has(name)) << name;
    ASSERT_EQ(out.entries().at(name).index(), entry.index()) << name << ": type changed";
  }
  const auto& d0 = in.get<double>("doubles/edge");
  const auto& d1 = out.get<double>("doubles/edge");
  ASSERT_EQ(d1.size(), d0.size());
  for (std::size_t i = 0; i < d0.size(); ++i)
    EXPECT_TRUE(same_bits(d0[i], d1[i])) << "value " << i << ": " << d0[i] << " vs " << d1[i];
  EXPECT_TRUE(std::signbit(d1[1])) << "-0.0 must keep its sign";
  EXPECT_EQ(d1[2], std::numeric_limits<double>::denorm_min());
  EXPECT_TRUE(out.get<double>("doubles/empty").empty());
  EXPECT_TRUE(same_bits(out.scalar("loop/time"), 0.30000000000000004));
  EXPECT_EQ(out.get<std::int64_t>("ints/i64"), in.get<std::int64_t>("ints/i64"));
  EXPECT_EQ(out.get<std::uint64_t>("ints/u64"), in.get<std::uint64_t>("ints/u64"));
  EXPECT_EQ(out.get<std::int32_t>("ints/i32"), in.get<std::int32_t>("ints/i32"));
  EXPECT_EQ(out.get<std::uint8_t>("ints/u8"), in.get<std::uint8_t>("ints/u8"));
  EXPECT_TRUE(out.get<std::uint8_t>("ints/u8_empty").empty());
  EXPECT_EQ(out.get<std::string>("text/strings"), in.get<std::string>("text/strings"));
  EXPECT_EQ(out.string("meta/deck"), in.string("meta/deck"));
  EXPECT_EQ(out.integer("a/deeply/nested/name"), 7);
  const CheckpointInfo info = checkpoint_info(dir / "checkpoint.h5");
  EXPECT_EQ(info.format_version, kCheckpointFormat);
  EXPECT_EQ(info.lbdem_version, LBDEM_VERSION);
}

TEST(Checkpoint, NanSurvivesAsNan) {
  TempDir dir("ckpt_nan");
  State in;
  in.put("x", std::vector<double>{std::numeric_limits<double>::quiet_NaN()});
  write_checkpoint(dir / "c.h5", in);
  EXPECT_TRUE(std::isnan(read_checkpoint(dir / "c.h5").scalar("x")));
}

/// A State of about 2 MB, so that truncating the file to half cuts through the data.
State big_state() {
  State s = sample_state();
  std::vector<double> f(250000);
  for (std::size_t i = 0; i < f.size(); ++i) f[i] = 1.0 + 1e-3 * std::sin(0.001 * double(i));
  s.put("fluid/f", std::move(f));
  return s;
}

TEST(Checkpoint, TruncatedFileIsRefusedNamingIt) {
  TempDir dir("ckpt_trunc");
  const auto path = dir / "checkpoint.h5";
  write_checkpoint(path, big_state());
  const auto size = std::filesystem::file_size(path);
  ASSERT_GT(size, 1000000u);
  std::filesystem::resize_file(path, size / 2);
  try {
    read_checkpoint(path);
    FAIL() << "a truncated checkpoint was accepted";
  } catch (const StateError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path.string()), std::string::npos) << m;
    EXPECT_NE(m.find("truncated"), std::string::npos) << m;
  }
}

TEST(Checkpoint, CorruptDataIsRefusedByItsChecksum) {
  TempDir dir("ckpt_corrupt");
  const auto path = dir / "checkpoint.h5";
  State s;
  std::vector<double> v(4096, 0.0);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = 12345.678 + double(i);
  s.put("particles/x", v);
  write_checkpoint(path, s);
  // Find the raw bytes of v[100] in the file and flip one bit of its mantissa.
  std::string bytes = test::read_text(path);
  char pattern[8];
  std::memcpy(pattern, &v[100], 8);
  const auto at = bytes.find(std::string(pattern, 8));
  ASSERT_NE(at, std::string::npos);
  bytes[at] = static_cast<char>(bytes[at] ^ 0x01);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  try {
    read_checkpoint(path);
    FAIL() << "a corrupt checkpoint was accepted";
  } catch (const StateError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("particles/x"), std::string::npos) << m;
    EXPECT_NE(m.find("corrupt"), std::string::npos) << m;
    EXPECT_NE(m.find(path.string()), std::string::npos) << m;
  }
}

TEST(Checkpoint, OtherFormatVersionIsRefused) {
  TempDir dir("ckpt_version");
  const auto path = dir / "checkpoint.h5";
  write_checkpoint(path, sample_state());
  {  // rewrite the root attribute as a future lbdem would have written it
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hid_t a = H5Aopen(f, "format_version", H5P_DEFAULT);
    ASSERT_GE(a, 0);
    const std::int64_t v = kCheckpointFormat + 1;
    ASSERT_GE(H5Awrite(a, H5T_NATIVE_INT64, &v), 0);
    H5Aclose(a);
    H5Fclose(f);
  }
  EXPECT_EQ(checkpoint_info(path).format_version, kCheckpointFormat + 1);
  try {
    read_checkpoint(path);
    FAIL() << "another format version was accepted";
  } catch (const StateError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("format version " + std::to_string(kCheckpointFormat + 1)), std::string::npos)
        << m;
    EXPECT_NE(m.find(path.string()), std::string::npos) << m;
  }
}

TEST(Checkpoint, MissingEntryIsRefusedNamingIt) {
  TempDir dir("ckpt_missing");
  write_checkpoint(dir / "c.h5", sample_state());
  const State s = read_checkpoint(dir / "c.h5");
  try {
    (void)s.get<double>("fluid/f");
    FAIL() << "a missing entry was returned";
  } catch (const StateError& e) {
    EXPECT_NE(std::string(e.what()).find("'fluid/f'"), std::string::npos) << e.what();
  }
  // a wrong length or type names the entry too
  EXPECT_THROW((void)s.get<double>("doubles/edge", 3), StateError);
  EXPECT_THROW((void)s.get<std::int32_t>("doubles/edge"), StateError);
}

TEST(Checkpoint, NotAFileOrNotHdf5IsRefused) {
  TempDir dir("ckpt_nofile");
  EXPECT_THROW(read_checkpoint(dir / "none.h5"), StateError);
  std::ofstream(dir / "text.h5") << "this is not HDF5\n";
  try {
    read_checkpoint(dir / "text.h5");
    FAIL();
  } catch (const StateError& e) {
    EXPECT_NE(std::string(e.what()).find("not an HDF5 file"), std::string::npos) << e.what();
  }
}

TEST(Checkpoint, FailedWriteKeepsThePreviousCheckpoint) {
  TempDir dir("ckpt_keep");
  const auto path = dir / "checkpoint.h5";
  State first;
  first.put_scalar("loop/step", std::int64_t{10});
  write_checkpoint(path, first);
  State bad = big_state();
  bad.put_scalar("/absolute", 1.0);  // refused while writing, after other entries went out
  EXPECT_THROW(write_checkpoint(path, bad), std::runtime_error);
  EXPECT_FALSE(std::filesystem::exists(dir / "checkpoint.h5.tmp"));
  EXPECT_EQ(read_checkpoint(path).integer("loop/step"), 10);
  // a stale temporary from a crash is replaced, and the checkpoint is overwritten atomically
  std::ofstream(dir / "checkpoint.h5.tmp") << "half a file";
  State second;
  second.put_scalar("loop/step", std::int64_t{20});
  write_checkpoint(path, second);
  EXPECT_EQ(read_checkpoint(path).integer("loop/step"), 20);
  EXPECT_FALSE(std::filesystem::exists(dir / "checkpoint.h5.tmp"));
}

TEST(Checkpoint, SeriesAndPvdContinueByteForByte) {
  // A restart rewrites series.csv and run.pvd from the checkpoint: the first n rows/entries
  // must come back as the same bytes the run wrote.
  TempDir dir("ckpt_series");
  CsvSeries csv(dir / "series.csv");
  const double rows[3][3] = {{0, 0.0, -0.0}, {1, 0.1 + 0.2, 1e-310}, {2, 1e308, -2.5}};
  for (const auto& r : rows) csv.add({{"step", r[0]}, {"time", r[1]}, {"x, \"quoted\"", r[2]}});
  PvdSeries pvd(dir / "run.pvd");
  pvd.add(0.0, 0, "fluid_000000.vti", "fluid");
  pvd.add(0.0, 1, "particles_000000.vtp", "particles");
  pvd.add(3e-5, 0, "fluid_000001.vti", "fluid");
  // the run's files after two rows and two entries
  CsvSeries csv2(dir / "series2.csv");
  for (int i = 0; i < 2; ++i)
    csv2.add({{"step", rows[i][0]}, {"time", rows[i][1]}, {"x, \"quoted\"", rows[i][2]}});
  csv2.write();
  PvdSeries pvd2(dir / "run2.pvd");
  pvd2.add(0.0, 0, "fluid_000000.vti", "fluid");
  pvd2.add(0.0, 1, "particles_000000.vtp", "particles");
  pvd2.write();
  State s;
  csv.save(s, "loop/", 2);
  pvd.save(s, "loop/", 2);
  write_checkpoint(dir / "c.h5", s);
  const State back = read_checkpoint(dir / "c.h5");
  CsvSeries csv3(dir / "series.csv");
  csv3.load(back, "loop/");
  PvdSeries pvd3(dir / "run.pvd");
  pvd3.load(back, "loop/");
  EXPECT_EQ(csv3.rows(), 2u);
  EXPECT_EQ(pvd3.size(), 2u);
  csv3.write();
  pvd3.write();
  EXPECT_EQ(test::read_text(dir / "series.csv"), test::read_text(dir / "series2.csv"));
  EXPECT_EQ(test::read_text(dir / "run.pvd"), test::read_text(dir / "run2.pvd"));
  // rows continue after the loaded ones with the same header check
  csv3.add({{"step", 2.0}, {"time", 1e308}, {"x, \"quoted\"", -2.5}});
  EXPECT_THROW(csv3.add({{"step", 3.0}}), std::runtime_error);
}

TEST(Checkpoint, ChecksumSeesEveryBit) {
  std::vector<double> v{1.0, -0.0, 3.0};
  const auto h = checksum64(v.data(), v.size() * 8);
  v[1] = 0.0;  // -0.0 → +0.0: one bit
  EXPECT_NE(checksum64(v.data(), v.size() * 8), h);
  EXPECT_NE(checksum64("ab", 2), checksum64("ba", 2));
  EXPECT_NE(checksum64("abc", 3), checksum64("abd", 3));
}

}  // namespace
}  // namespace lbdem::io
