// VTK XML output through the VTK 9 library: .vti (vtkImageData) for lattice fields, .vtp
// (vtkPolyData with one vertex cell per point) for particles. Binary appended data, zlib
// compressed, 64-bit headers (arrays above 4 GiB). Each file is written by VTK to a
// temporary name and renamed into place (atomic_file.hpp).
//
// The caller's vectors are handed to VTK without a copy (SetVoidArray with save = 1: VTK
// never frees or writes them); they outlive the writer, which exists only inside a call.
#include "lbdem/io/vtk_writers.hpp"

#include <vtkCallbackCommand.h>
#include <vtkCellArray.h>
#include <vtkCommand.h>
#include <vtkDoubleArray.h>
#include <vtkErrorCode.h>
#include <vtkExecutive.h>
#include <vtkFloatArray.h>
#include <vtkIdTypeArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkTypeInt32Array.h>
#include <vtkTypeInt64Array.h>
#include <vtkXMLImageDataWriter.h>
#include <vtkXMLPolyDataWriter.h>
#include <vtkXMLWriter.h>

#include <numeric>
#include <set>
#include <stdexcept>
#include <string>

#include "lbdem/io/atomic_file.hpp"

namespace lbdem::io {

std::size_t DataArray::tuples() const {
  const std::size_t c = components > 0 ? static_cast<std::size_t>(components) : 1;
  if (!f64.empty()) return f64.size() / c;
  if (!f32.empty()) return f32.size() / c;
  if (!i32.empty()) return i32.size() / c;
  if (!i64.empty()) return i64.size() / c;
  return 0;
}

namespace {

namespace fs = std::filesystem;

/// The compressor of every file written (set_vtk_compressor). Default: zlib level 1, about
/// 1.7x faster than zlib's default level 5 for the same size on lattice fields. For large 3D
/// frames LZ4 is ~4x faster again (files ~30 % larger): measured on a 128^3 frame (density,
/// velocity, solid; 75.5 MB raw): zlib-1 2.8 s / 42.7 MB, zlib-5 4.9 s, lz4 0.7 s / 55 MB,
/// none 0.6 s (including the fsync).
struct CompressorChoice {
  int type = vtkXMLWriterBase::ZLIB;
  int level = 1;
};
CompressorChoice& compressor_choice() {
  static CompressorChoice choice;
  return choice;
}

std::string where(const fs::path& path) {
  std::string s(1, '\'');  // built by appending: GCC 12 warns (-Wrestrict) on "'" + string
  s += path.string();
  s += '\'';
  return s;
}

/// Number of values held and how many of the four vectors are non-empty.
std::size_t value_count(const DataArray& a, int& used) {
  used = int(!a.f64.empty()) + int(!a.f32.empty()) + int(!a.i32.empty()) + int(!a.i64.empty());
  return a.f64.size() + a.f32.size() + a.i32.size() + a.i64.size();
}

/// Throw unless every array is well formed and has exactly `tuples` tuples.
void check_arrays(const fs::path& path, const std::vector<DataArray>& arrays, std::size_t tuples,
                  const std::string& what) {
  std::set<std::string> names;
  for (const DataArray& a : arrays) {
    const std::string id = "array '" + a.name + "' for " + where(path);
    if (a.name.empty()) throw std::runtime_error("unnamed point-data array for " + where(path));
    if (!names.insert(a.name).second) {
      throw std::runtime_error("duplicate point-data array name '" + a.name + "' for " +
                               where(path));
    }
    if (a.components < 1) {
      throw std::runtime_error(id + ": components = " + std::to_string(a.components) +
                               " (must be 1 or more)");
    }
    int used = 0;
    const std::size_t n = value_count(a, used);
    if (used > 1) {
      throw std::runtime_error(id +
                               ": more than one of f64/f32/i32/i64 is filled; use exactly one");
    }
    const std::size_t expected = tuples * static_cast<std::size_t>(a.components);
    if (n != expected) {
      throw std::runtime_error(id + ": holds " + std::to_string(n) + " values, expected " +
                               std::to_string(expected) + " (" + std::to_string(tuples) + " " +
                               what + " x " + std::to_string(a.components) + " components)");
    }
  }
}

template <class VtkArray, class T>
vtkSmartPointer<vtkDataArray> wrap(const std::string& name, int components,
                                   const std::vector<T>& v) {
  auto arr = vtkSmartPointer<VtkArray>::New();
  arr->SetName(name.c_str());
  arr->SetNumberOfComponents(components);
  // save = 1: VTK does not own (or modify) the caller's memory; the writer only reads it.
  arr->SetVoidArray(const_cast<T*>(v.data()), static_cast<vtkIdType>(v.size()), 1);
  return arr;
}

vtkSmartPointer<vtkDataArray> to_vtk(const DataArray& a) {
  if (!a.f32.empty()) return wrap<vtkFloatArray>(a.name, a.components, a.f32);
  if (!a.i32.empty()) return wrap<vtkTypeInt32Array>(a.name, a.components, a.i32);
  if (!a.i64.empty()) return wrap<vtkTypeInt64Array>(a.name, a.components, a.i64);
  return wrap<vtkDoubleArray>(a.name, a.components, a.f64);  // also the empty array
}

void add_point_data(vtkPointData* pd, const std::vector<DataArray>& arrays) {
  for (const DataArray& a : arrays) pd->AddArray(to_vtk(a));
}

void configure(vtkXMLWriter* w) {
  w->SetDataModeToAppended();
  w->EncodeAppendedDataOff();  // raw binary, not base64
  w->SetHeaderTypeToUInt64();
  const CompressorChoice& c = compressor_choice();
  w->SetCompressorType(c.type);
  if (c.type != vtkXMLWriterBase::NONE) w->SetCompressionLevel(c.level);
  w->SetByteOrderToLittleEndian();
}

/// Collects the writer's and its executive's error messages, so that they go into the
/// exception instead of VTK's output window (stderr).
class ErrorCollector {
 public:
  explicit ErrorCollector(vtkAlgorithm* algorithm) {
    callback_->SetClientData(&text_);
    callback_->SetCallback([](vtkObject*, unsigned long, void* client, void* call) {
      auto* text = static_cast<std::string*>(client);
      if (call) {
        std::string msg = static_cast<const char*>(call);
        // keep the first line; the executive appends a dump of the pipeline request
        msg = msg.substr(0, msg.find('\n'));
        if (!text->empty()) *text += "; ";
        *text += msg;
      }
    });
    algorithm->AddObserver(vtkCommand::ErrorEvent, callback_);
    algorithm->AddObserver(vtkCommand::WarningEvent, callback_);
    algorithm->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, callback_);
  }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
  vtkNew<vtkCallbackCommand> callback_;
};

/// Run `w` into `tmp`; throw with the VTK error text if it fails.
void run_writer(vtkXMLWriter* w, const fs::path& tmp, const fs::path& target) {
  ErrorCollector errors(w);
  w->SetFileName(tmp.c_str());
  const int ok = w->Write();
  const unsigned long code = w->GetErrorCode();
  if (ok != 1 || code != 0) {
    const char* text = vtkErrorCode::GetStringFromErrorCode(code);
    std::string msg = "VTK could not write " + where(target) + " (via temporary " + where(tmp) +
                      "): " + (text && *text ? text : "error");
    if (!errors.text().empty()) msg += " [" + errors.text() + "]";
    throw std::runtime_error(msg);
  }
}

}  // namespace

/// Select the compressor for all later files: "zlib" (default), "lz4", "lzma" or "none";
/// `level` 1 (fastest) to 9 (smallest). Call before writing starts (not thread-safe).
/// Not yet declared in vtk_writers.hpp: the lead may add
///   void set_vtk_compressor(const std::string& name, int level = 1);
void set_vtk_compressor(const std::string& name, int level) {
  CompressorChoice c;
  if (name == "zlib") {
    c.type = vtkXMLWriterBase::ZLIB;
  } else if (name == "lz4") {
    c.type = vtkXMLWriterBase::LZ4;
  } else if (name == "lzma") {
    c.type = vtkXMLWriterBase::LZMA;
  } else if (name == "none") {
    c.type = vtkXMLWriterBase::NONE;
  } else {
    throw std::runtime_error("unknown VTK compressor '" + name +
                             "': use one of zlib, lz4, lzma, none");
  }
  if (level < 1 || level > 9) {
    throw std::runtime_error("VTK compression level " + std::to_string(level) +
                             " out of range: use 1 (fastest) to 9 (smallest)");
  }
  c.level = level;
  compressor_choice() = c;
}

void write_vti(const fs::path& path, const ImageGrid& grid,
               const std::vector<DataArray>& point_data) {
  for (int d = 0; d < 3; ++d) {
    if (grid.nodes[d] < 1) {
      throw std::runtime_error("write_vti " + where(path) + ": nodes[" + std::to_string(d) +
                               "] = " + std::to_string(grid.nodes[d]) + " (must be >= 1)");
    }
  }
  if (!(grid.spacing > 0)) {
    throw std::runtime_error("write_vti " + where(path) + ": spacing must be > 0");
  }
  const std::size_t points = static_cast<std::size_t>(grid.nodes[0]) *
                             static_cast<std::size_t>(grid.nodes[1]) *
                             static_cast<std::size_t>(grid.nodes[2]);
  check_arrays(path, point_data, points,
               "grid nodes (" + std::to_string(grid.nodes[0]) + "x" +
                   std::to_string(grid.nodes[1]) + "x" + std::to_string(grid.nodes[2]) + ")");

  vtkNew<vtkImageData> image;
  image->SetDimensions(grid.nodes[0], grid.nodes[1], grid.nodes[2]);
  image->SetOrigin(grid.origin[0], grid.origin[1], grid.origin[2]);
  image->SetSpacing(grid.spacing, grid.spacing, grid.spacing);
  add_point_data(image->GetPointData(), point_data);

  vtkNew<vtkXMLImageDataWriter> writer;
  configure(writer);
  writer->SetInputData(image);
  write_atomically(path, [&](const fs::path& tmp) { run_writer(writer, tmp, path); });
}

void write_vtp(const fs::path& path, const std::vector<double>& xyz,
               const std::vector<DataArray>& point_data) {
  if (xyz.size() % 3 != 0) {
    throw std::runtime_error("write_vtp " + where(path) + ": xyz holds " +
                             std::to_string(xyz.size()) + " values, not a multiple of 3");
  }
  const std::size_t n = xyz.size() / 3;
  check_arrays(path, point_data, n, "points");

  auto coords = vtkSmartPointer<vtkDoubleArray>::New();
  coords->SetNumberOfComponents(3);
  coords->SetVoidArray(const_cast<double*>(xyz.data()), static_cast<vtkIdType>(xyz.size()), 1);
  vtkNew<vtkPoints> points;
  points->SetData(coords);

  // One vertex cell per point: offsets 0..n, connectivity 0..n-1.
  vtkNew<vtkIdTypeArray> offsets;
  offsets->SetNumberOfValues(static_cast<vtkIdType>(n + 1));
  std::iota(offsets->GetPointer(0), offsets->GetPointer(0) + n + 1, vtkIdType(0));
  vtkNew<vtkIdTypeArray> connectivity;
  connectivity->SetNumberOfValues(static_cast<vtkIdType>(n));
  std::iota(connectivity->GetPointer(0), connectivity->GetPointer(0) + n, vtkIdType(0));
  vtkNew<vtkCellArray> verts;
  verts->SetData(offsets, connectivity);

  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetVerts(verts);
  add_point_data(poly->GetPointData(), point_data);

  vtkNew<vtkXMLPolyDataWriter> writer;
  configure(writer);
  writer->SetInputData(poly);
  write_atomically(path, [&](const fs::path& tmp) { run_writer(writer, tmp, path); });
}

}  // namespace lbdem::io
