// Write .vti / .vtp files with known values and read them back with VTK's own readers.
#include <gtest/gtest.h>
#include <vtkCellArray.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkType.h>
#include <vtkXMLImageDataReader.h>
#include <vtkXMLPolyDataReader.h>

#include <cmath>
#include <initializer_list>
#include <stdexcept>
#include <string>

#include "lbdem/io/vtk_writers.hpp"
#include "temp_dir.hpp"

namespace lbdem::io {
// Defined in vtk_writers.cpp, not (yet) declared in the header.
void set_vtk_compressor(const std::string& name, int level);
namespace {

using test::read_text;
using test::TempDir;

/// The readers return vtkIntArray / vtkLongArray rather than vtkTypeInt32Array etc.: check
/// signedness and width instead of the class.
bool signed_integer(vtkDataArray* a, int bytes) {
  const int t = a->GetDataType();
  const bool is_signed_int = t == VTK_SHORT || t == VTK_INT || t == VTK_LONG ||
                             t == VTK_LONG_LONG || t == VTK_ID_TYPE || t == VTK_SIGNED_CHAR;
  return is_signed_int && a->GetDataTypeSize() == bytes;
}

/// A 3D grid with a double scalar, a double vector, a float and an int flag: values
/// are distinct functions of the node index, so a transposed axis would be caught.
struct Fixture3d {
  ImageGrid grid;
  std::vector<DataArray> arrays;
  Fixture3d() {
    grid.nodes = {5, 4, 3};
    grid.origin = {0.125, -0.5, 2.0};
    grid.spacing = 0.25;
    const std::size_t n = 5 * 4 * 3;
    DataArray rho{"density", 1, {}, {}, {}, {}};
    DataArray u{"velocity", 3, {}, {}, {}, {}};
    DataArray p{"pressure_f32", 1, {}, {}, {}, {}};
    DataArray flag{"solid", 1, {}, {}, {}, {}};
    for (std::size_t i = 0; i < n; ++i) {
      rho.f64.push_back(1.0 + 1e-3 * double(i) + 1.0 / 3.0);
      u.f64.push_back(std::sin(double(i)));
      u.f64.push_back(-double(i) * 1e-7);
      u.f64.push_back(1e300 / double(i + 1));
      p.f32.push_back(float(i) * 0.1f);
      flag.i32.push_back(int(i % 7) - 3);
    }
    arrays = {rho, u, p, flag};
  }
};

TEST(VtkWriters, TuplesCountsTheUsedVector) {
  DataArray a{"a", 3, {1, 2, 3, 4, 5, 6}, {}, {}, {}};
  EXPECT_EQ(a.tuples(), 2u);
  DataArray b{"b", 1, {}, {}, {}, {7, 8, 9}};
  EXPECT_EQ(b.tuples(), 3u);
  DataArray c{"c", 1, {}, {}, {}, {}};
  EXPECT_EQ(c.tuples(), 0u);
}

TEST(VtkWriters, VtiRoundTripThroughVtkReader) {
  TempDir dir("vti");
  Fixture3d fx;
  const auto path = dir / "fluid_000001.vti";
  write_vti(path, fx.grid, fx.arrays);
  EXPECT_EQ(dir.temporaries(), 0);

  // Binary appended, zlib-compressed (the format the issue asks for).
  const std::string text = read_text(path);
  EXPECT_NE(text.find("compressor=\"vtkZLibDataCompressor\""), std::string::npos);
  EXPECT_NE(text.find("format=\"appended\""), std::string::npos);
  EXPECT_NE(text.find("<AppendedData encoding=\"raw\">"), std::string::npos);

  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkImageData* img = reader->GetOutput();
  ASSERT_NE(img, nullptr);
  int dims[3];
  img->GetDimensions(dims);
  EXPECT_EQ(dims[0], 5);
  EXPECT_EQ(dims[1], 4);
  EXPECT_EQ(dims[2], 3);
  double sp[3], org[3];
  img->GetSpacing(sp);
  img->GetOrigin(org);
  for (int d = 0; d < 3; ++d) {
    EXPECT_EQ(sp[d], 0.25);
    EXPECT_EQ(org[d], fx.grid.origin[d]);
  }
  vtkPointData* pd = img->GetPointData();
  ASSERT_EQ(pd->GetNumberOfArrays(), 4);

  // Point (i,j,k) sits at origin + spacing*(i,j,k) and has flat index i + nx*(j + ny*k).
  double x[3];
  img->GetPoint(1 + 5 * (2 + 4 * 1), x);
  EXPECT_DOUBLE_EQ(x[0], 0.125 + 0.25);
  EXPECT_DOUBLE_EQ(x[1], -0.5 + 0.5);
  EXPECT_DOUBLE_EQ(x[2], 2.25);

  for (const DataArray& want : fx.arrays) {
    vtkDataArray* got = pd->GetArray(want.name.c_str());
    ASSERT_NE(got, nullptr) << want.name;
    EXPECT_EQ(got->GetNumberOfComponents(), want.components) << want.name;
    ASSERT_EQ(std::size_t(got->GetNumberOfTuples()), want.tuples()) << want.name;
    if (!want.f64.empty()) {
      auto* d = vtkDoubleArray::SafeDownCast(got);
      ASSERT_NE(d, nullptr) << want.name << " must stay double";
      for (std::size_t i = 0; i < want.f64.size(); ++i) {
        ASSERT_EQ(d->GetValue(vtkIdType(i)), want.f64[i]) << want.name << " value " << i;
      }
    } else if (!want.f32.empty()) {
      auto* f = vtkFloatArray::SafeDownCast(got);
      ASSERT_NE(f, nullptr) << want.name << " must stay float";
      for (std::size_t i = 0; i < want.f32.size(); ++i) {
        ASSERT_EQ(f->GetValue(vtkIdType(i)), want.f32[i]) << want.name << " value " << i;
      }
    } else {
      // The reader returns vtkIntArray for Int32; check the stored type, then the values
      // (exact in double).
      EXPECT_TRUE(signed_integer(got, 4)) << want.name;
      for (std::size_t i = 0; i < want.i32.size(); ++i) {
        ASSERT_EQ(got->GetComponent(vtkIdType(i), 0), double(want.i32[i]))
            << want.name << " value " << i;
      }
    }
  }
}

TEST(VtkWriters, OtherCompressorsRoundTrip) {
  TempDir dir("vticomp");
  Fixture3d fx;
  for (const char* name : {"lz4", "none", "lzma", "zlib"}) {
    set_vtk_compressor(name, 1);
    const auto path = dir / (std::string(name) + ".vti");
    write_vti(path, fx.grid, fx.arrays);
    vtkNew<vtkXMLImageDataReader> reader;
    reader->SetFileName(path.c_str());
    reader->Update();
    vtkDataArray* u = reader->GetOutput()->GetPointData()->GetArray("velocity");
    ASSERT_NE(u, nullptr) << name;
    for (std::size_t i = 0; i < fx.arrays[1].f64.size(); ++i) {
      ASSERT_EQ(u->GetComponent(vtkIdType(i / 3), int(i % 3)), fx.arrays[1].f64[i]) << name;
    }
  }
  EXPECT_THROW(set_vtk_compressor("gzip", 1), std::runtime_error);
  EXPECT_THROW(set_vtk_compressor("zlib", 0), std::runtime_error);
  set_vtk_compressor("zlib", 1);  // the default, for the other tests
}

TEST(VtkWriters, Vti2dAndOverwrite) {
  TempDir dir("vti2d");
  ImageGrid g;
  g.nodes = {3, 2, 1};
  g.spacing = 1e-4;
  DataArray a{"p", 1, {1, 2, 3, 4, 5, 6}, {}, {}, {}};
  const auto path = dir / "f.vti";
  write_vti(path, g, {a});
  a.f64 = {6, 5, 4, 3, 2, 1};
  write_vti(path, g, {a});  // replaces the first file in place
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  int dims[3];
  reader->GetOutput()->GetDimensions(dims);
  EXPECT_EQ(dims[0], 3);
  EXPECT_EQ(dims[1], 2);
  EXPECT_EQ(dims[2], 1);
  vtkDataArray* p = reader->GetOutput()->GetPointData()->GetArray("p");
  ASSERT_NE(p, nullptr);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(p->GetTuple1(i), 6.0 - i);
  EXPECT_EQ(dir.temporaries(), 0);
}

TEST(VtkWriters, VtiSizeMismatchThrowsAndWritesNothing) {
  TempDir dir("vtibad");
  Fixture3d fx;
  fx.arrays[1].f64.pop_back();  // velocity one value short
  const auto path = dir / "bad.vti";
  try {
    write_vti(path, fx.grid, fx.arrays);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("velocity"), std::string::npos) << what;
    EXPECT_NE(what.find("expected 180"), std::string::npos) << what;
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_EQ(dir.temporaries(), 0);

  Fixture3d two;
  two.arrays[0].f32 = {1.0f};  // two vectors filled
  EXPECT_THROW(write_vti(path, two.grid, two.arrays), std::runtime_error);
  Fixture3d dup;
  dup.arrays[1].name = "density";
  EXPECT_THROW(write_vti(path, dup.grid, dup.arrays), std::runtime_error);
  Fixture3d zero;
  zero.grid.nodes[2] = 0;
  EXPECT_THROW(write_vti(path, zero.grid, zero.arrays), std::runtime_error);
}

TEST(VtkWriters, PreviousFileSurvivesAFailedWrite) {
  TempDir dir("vtikeep");
  Fixture3d fx;
  const auto path = dir / "keep.vti";
  write_vti(path, fx.grid, fx.arrays);
  const std::string before = read_text(path);
  fx.arrays[0].f64.push_back(1.0);
  EXPECT_THROW(write_vti(path, fx.grid, fx.arrays), std::runtime_error);
  EXPECT_EQ(read_text(path), before);
}

TEST(VtkWriters, MissingFolderThrows) {
  TempDir dir("vtinofolder");
  Fixture3d fx;
  try {
    write_vti(dir / "nope" / "x.vti", fx.grid, fx.arrays);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("x.vti"), std::string::npos) << what;
    EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
  }
}

TEST(VtkWriters, VtpRoundTripThroughVtkReader) {
  TempDir dir("vtp");
  const std::size_t n = 7;
  std::vector<double> xyz;
  DataArray v{"velocity", 3, {}, {}, {}, {}};
  DataArray r{"radius", 1, {}, {}, {}, {}};
  DataArray id{"id", 1, {}, {}, {}, {}};
  DataArray nc{"contacts", 1, {}, {}, {}, {}};
  for (std::size_t i = 0; i < n; ++i) {
    xyz.insert(xyz.end(), {0.1 * double(i), -1e-6 * double(i), 1.0 / double(i + 3)});
    v.f64.insert(v.f64.end(), {double(i), 2.0 * double(i), -3.0 * double(i)});
    r.f64.push_back(1e-6 * (1.0 + double(i) / 7.0));
    id.i64.push_back(std::int64_t(1) << 40 | std::int64_t(i));
    nc.i32.push_back(int(i));
  }
  const auto path = dir / "particles_000003.vtp";
  write_vtp(path, xyz, {v, r, id, nc});
  EXPECT_EQ(dir.temporaries(), 0);
  EXPECT_NE(read_text(path).find("compressor=\"vtkZLibDataCompressor\""), std::string::npos);

  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkPolyData* poly = reader->GetOutput();
  ASSERT_EQ(poly->GetNumberOfPoints(), vtkIdType(n));
  EXPECT_EQ(poly->GetNumberOfVerts(), vtkIdType(n));
  EXPECT_EQ(poly->GetVerts()->GetNumberOfConnectivityIds(), vtkIdType(n));
  for (std::size_t i = 0; i < n; ++i) {
    double x[3];
    poly->GetPoint(vtkIdType(i), x);
    for (int d = 0; d < 3; ++d) ASSERT_EQ(x[d], xyz[3 * i + d]);
  }
  vtkPointData* pd = poly->GetPointData();
  auto* gv = vtkDoubleArray::SafeDownCast(pd->GetArray("velocity"));
  auto* gr = vtkDoubleArray::SafeDownCast(pd->GetArray("radius"));
  vtkDataArray* gid = pd->GetArray("id");
  vtkDataArray* gnc = pd->GetArray("contacts");
  ASSERT_TRUE(gv && gr && gid && gnc);
  EXPECT_TRUE(signed_integer(gid, 8));
  EXPECT_TRUE(signed_integer(gnc, 4));
  EXPECT_EQ(gv->GetNumberOfComponents(), 3);
  for (std::size_t i = 0; i < 3 * n; ++i) ASSERT_EQ(gv->GetValue(vtkIdType(i)), v.f64[i]);
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(gr->GetValue(vtkIdType(i)), r.f64[i]);
    ASSERT_EQ(gid->GetComponent(vtkIdType(i), 0), double(id.i64[i]));  // < 2^53: exact
    ASSERT_EQ(gnc->GetComponent(vtkIdType(i), 0), double(nc.i32[i]));
  }
}

TEST(VtkWriters, VtpEmptyAndBadSizes) {
  TempDir dir("vtpbad");
  const auto empty = dir / "empty.vtp";
  write_vtp(empty, {}, {DataArray{"radius", 1, {}, {}, {}, {}}});
  vtkNew<vtkXMLPolyDataReader> reader;
  reader->SetFileName(empty.c_str());
  reader->Update();
  EXPECT_EQ(reader->GetOutput()->GetNumberOfPoints(), 0);

  EXPECT_THROW(write_vtp(dir / "a.vtp", {1, 2}, {}), std::runtime_error);  // not xyz triples
  DataArray r{"radius", 1, {1.0}, {}, {}, {}};
  EXPECT_THROW(write_vtp(dir / "b.vtp", {0, 0, 0, 1, 1, 1}, {r}), std::runtime_error);
  EXPECT_FALSE(std::filesystem::exists(dir / "b.vtp"));
  EXPECT_EQ(dir.temporaries(), 0);
}

}  // namespace
}  // namespace lbdem::io
