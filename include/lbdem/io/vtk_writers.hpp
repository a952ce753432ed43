// ParaView-ready output through the VTK library (XML, binary, compressed):
// image data (.vti) for lattice fields, poly data (.vtp) for particles.
#pragma once
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace lbdem::io {

/// One point-data array. Exactly one of the data vectors is used; `components` is 1 or 3.
struct DataArray {
  std::string name;
  int components = 1;
  std::vector<double> f64;        ///< double data (x fastest, then y, then z for images)
  std::vector<float> f32;         ///< float data (smaller files)
  std::vector<std::int32_t> i32;  ///< integer data (flags, counts)
  std::vector<std::int64_t> i64;  ///< ids
  std::size_t tuples() const;
};

/// Regular grid of nodes: `nodes` per axis (nz = 1 in 2D), node (i,j,k) at origin +
/// spacing·(i,j,k).
struct ImageGrid {
  std::array<int, 3> nodes{1, 1, 1};
  std::array<double, 3> origin{0, 0, 0};
  double spacing = 1;
};

/// Write a .vti file atomically. Throws std::runtime_error on failure (size mismatch, I/O).
void write_vti(const std::filesystem::path& path, const ImageGrid& grid,
               const std::vector<DataArray>& point_data);

/// Write a .vtp file of points (xyz interleaved, 3·N values, m) with vertex cells, atomically.
void write_vtp(const std::filesystem::path& path, const std::vector<double>& xyz,
               const std::vector<DataArray>& point_data);

}  // namespace lbdem::io
