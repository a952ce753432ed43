// `lbdem bench fluid`: MLUPS of the fused sweep on periodic boxes beside this machine's
// memory bandwidth (roofline = bandwidth / (2·Q·sizeof(real)) cell updates per second).
#include <fmt/format.h>
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <string>

#include "lbdem/core/bandwidth.hpp"
#include "lbdem/fluid/fluid_module.hpp"
#include "lbdem/fluid/fluid_solver.hpp"
#include "lbdem/lattice/d2q9.hpp"
#include "lbdem/lattice/d3q19.hpp"

namespace lbdem::fluid {
namespace {

struct BenchCase {
  const char* lattice;
  int n;
  bool single;
};

struct BenchResult {
  double mlups = 0, seconds = 0;
  long steps = 0;
};

template <class L, class T>
BenchResult bench_one(int n, bool quick) {
  SolverSetup s;
  s.n = {n, n, L::D == 3 ? n : 1};
  s.periodic = {true, true, true};
  s.tau = 0.8;
  s.G = {1e-6, 0, 0};
  s.force = true;
  auto solver = make_solver<L, T>(s);
  solver->initialize([](int, int, int, double& rho, double* u) {
    rho = 1;
    u[0] = u[1] = u[2] = 0;
  });
  const double cells = double(n) * n * (L::D == 3 ? n : 1);
  // warm up (page faults, caches), then time three blocks of steps of ≥ target/3 s each and
  // keep the best block (like STREAM's best-of: the machine may be shared)
  for (int i = 0; i < 2; ++i) solver->step();
  const double target = quick ? 0.05 : 1.5;
  BenchResult r;
  using clock = std::chrono::steady_clock;
  for (int block = 0; block < 3; ++block) {
    const auto t0 = clock::now();
    double elapsed = 0;
    long steps = 0;
    while (elapsed < target / 3 || steps < 2) {
      solver->step();
      ++steps;
      elapsed = std::chrono::duration<double>(clock::now() - t0).count();
    }
    const double mlups = cells * double(steps) / elapsed / 1e6;
    r.steps += steps;
    if (mlups > r.mlups) {
      r.mlups = mlups;
      r.seconds = elapsed;
    }
  }
  return r;
}

BenchResult dispatch(const BenchCase& c, bool quick) {
  const bool d3 = std::string(c.lattice) == "D3Q19";
  if (d3)
    return c.single ? bench_one<lattice::D3Q19, float>(c.n, quick)
                    : bench_one<lattice::D3Q19, double>(c.n, quick);
  return c.single ? bench_one<lattice::D2Q9, float>(c.n, quick)
                  : bench_one<lattice::D2Q9, double>(c.n, quick);
}

}  // namespace

int run_bench(const BenchOptions& o) {
  std::vector<BenchCase> cases;
  if (o.quick)
    cases = {{"D2Q9", 64, false}, {"D3Q19", 24, false}, {"D3Q19", 24, true}};
  else
    cases = {{"D2Q9", 512, false},  {"D2Q9", 2048, false}, {"D3Q19", 128, false},
             {"D3Q19", 256, false}, {"D2Q9", 2048, true},  {"D3Q19", 256, true}};
  std::map<int, BandwidthResult> bw;
  for (int t : o.threads) {
    bw[t] = o.quick ? measure_bandwidth(t, std::size_t(64) << 20, 2) : measure_bandwidth(t);
  }
  if (!o.json) {
    for (int t : o.threads)
      fmt::print(
          "memory bandwidth, {} thread(s): copy {:.1f} GB/s, triad {:.1f} GB/s "
          "(streaming stores, read + write)\n",
          t, bw[t].copy_gbs, bw[t].triad_gbs);
    fmt::print("{:<6} {:>9} {:>6} {:>7} {:>9} {:>9} {:>10} {:>9} {:>8}\n", "lattice", "cells",
               "real", "threads", "steps", "MLUPS", "GB/s(eff)", "roofline", "fraction");
  }
  for (const auto& c : cases) {
    const int q = std::string(c.lattice) == "D3Q19" ? 19 : 9;
    const int d = q == 19 ? 3 : 2;
    const double cells = d == 3 ? double(c.n) * c.n * c.n : double(c.n) * c.n;
    const double bytes = 2.0 * q * (c.single ? 4 : 8);
    for (int t : o.threads) {
      omp_set_num_threads(t);
      const BenchResult r = dispatch(c, o.quick);
      const double gbs = bw[t].best_gbs();
      const double roof = gbs > 0 ? gbs * 1e9 / bytes / 1e6 : 0.0;
      const double frac = roof > 0 ? r.mlups / roof : 0.0;
      const double eff = r.mlups * 1e6 * bytes / 1e9;
      if (o.json)
        fmt::print(
            "{{\"bench\": \"fluid\", \"lattice\": \"{}\", \"n\": {}, \"cells\": {:.0f}, "
            "\"precision\": \"{}\", \"threads\": {}, \"steps\": {}, \"seconds\": {:.4f}, "
            "\"mlups\": {:.3f}, \"bandwidth_gbs\": {:.3f}, \"effective_gbs\": {:.3f}, "
            "\"roofline_mlups\": {:.3f}, \"fraction\": {:.4f}}}\n",
            c.lattice, c.n, cells, c.single ? "single" : "double", t, r.steps, r.seconds, r.mlups,
            gbs, eff, roof, frac);
      else
        fmt::print("{:<6} {:>9.0f} {:>6} {:>7} {:>9} {:>9.1f} {:>10.1f} {:>9.1f} {:>8.3f}\n",
                   c.lattice, cells, c.single ? "float" : "double", t, r.steps, r.mlups, eff, roof,
                   frac);
      std::fflush(stdout);
    }
  }
  return 0;
}

}  // namespace lbdem::fluid
