// Writes a small run folder through lbdem_io (two fluid frames, two particle frames, run.pvd,
// series.csv) for test_output_tools, which reads it back with tools/check_vtk.py (python VTK)
// and tools/plot_series.py.   usage: make_sample_run OUTDIR [nan|missing]
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "lbdem/io/series.hpp"
#include "lbdem/io/vtk_writers.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: make_sample_run OUTDIR [nan|missing]\n");
    return 2;
  }
  namespace io = lbdem::io;
  const std::filesystem::path out = argv[1];
  const std::string mode = argc > 2 ? argv[2] : "";
  std::filesystem::create_directories(out);
  io::PvdSeries pvd(out / "run.pvd");
  io::CsvSeries csv(out / "series.csv");
  io::ImageGrid grid;
  grid.nodes = {8, 6, 1};
  grid.spacing = 0.5e-3;
  grid.origin = {0.25e-3, 0.25e-3, 0};
  const std::size_t n = 8 * 6;
  for (int frame = 0; frame < 2; ++frame) {
    const double t = 1e-3 * frame;
    io::DataArray rho{"density", 1, {}, {}, {}, {}}, u{"velocity", 3, {}, {}, {}, {}};
    io::DataArray solid{"solid", 1, {}, {}, {}, {}};
    for (std::size_t i = 0; i < n; ++i) {
      rho.f64.push_back(1000.0 + double(i) * 1e-3);
      u.f64.insert(u.f64.end(), {1e-3 * std::sin(double(i) + t), 0.0, 0.0});
      solid.i32.push_back(i < 8 ? 1 : 0);
    }
    if (mode == "nan" && frame == 1) u.f64[7] = std::nan("");
    char name[64];
    std::snprintf(name, sizeof name, "fluid_%06d.vti", frame);
    io::write_vti(out / name, grid, {rho, u, solid});
    pvd.add(t, 0, name);
    std::vector<double> xyz = {1e-3, 1e-3, 0, 2e-3, 1.5e-3 + t, 0};
    io::DataArray r{"radius", 1, {1e-4, 2e-4}, {}, {}, {}};
    io::DataArray id{"id", 1, {}, {}, {}, {0, 1}};
    std::snprintf(name, sizeof name, "particles_%06d.vtp", frame);
    io::write_vtp(out / name, xyz, {r, id});
    pvd.add(t, 1, name);
    csv.add({{"time", t}, {"mass", 1.0 - 1e-15 * frame}, {"kinetic_energy", 1e-9 * (frame + 1)}});
  }
  if (mode == "missing") pvd.add(2e-3, 0, "fluid_000002.vti");
  pvd.write();
  csv.write();
  std::printf("wrote %s\n", out.c_str());
  return 0;
}
