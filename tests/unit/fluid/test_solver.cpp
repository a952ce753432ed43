// The one-lattice solver (AA pattern) against a plain two-lattice reference written here: the
// same collision per node, the streaming done by index (periodic images, halfway bounce-back
// on walls and solid nodes, NEQ-extrapolated open ends). Both storages of the AA pattern are
// reached (odd and even step counts), and a checkpoint is loaded into the other storage.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <vector>

#include "lbdem/fluid/boundary.hpp"
#include "lbdem/fluid/collision.hpp"
#include "lbdem/fluid/fluid_solver.hpp"
#include "lbdem/lattice/d2q9.hpp"
#include "lbdem/lattice/d3q19.hpp"

namespace lbdem::fluid {
namespace {

struct Box {
  int n[3];
  bool periodic[3];
  bool open_x;
  std::vector<std::uint8_t> solid;
  Index at(int i, int j, int k) const { return Index(i) + Index(n[0]) * (j + Index(n[1]) * k); }
  Index size() const { return Index(n[0]) * n[1] * n[2]; }
};

/// A channel: walls at y ends, periodic in z (3D), open or periodic x ends, an obstacle.
template <class L>
Box make_box(bool open_x, int nx, int ny, int nz) {
  Box b{{nx, ny, L::D == 3 ? nz : 1}, {!open_x, false, true}, open_x, {}};
  b.solid.assign(b.size(), 0);
  for (int k = 0; k < b.n[2]; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double dx = i - nx / 3.0, dy = j - ny / 2.0;
        if (dx * dx + dy * dy < 4.5) b.solid[b.at(i, j, k)] = 1;
      }
  return b;
}

template <class L>
SolverSetup setup_of(const Box& b) {
  SolverSetup s;
  s.n = {b.n[0], b.n[1], b.n[2]};
  s.periodic = {b.periodic[0], b.periodic[1], L::D == 3 && b.periodic[2]};
  s.solid = b.solid;
  s.tau = 0.7;
  s.G = {b.open_x ? 0.0 : 2e-5, 0, 0};
  s.force = !b.open_x;
  s.open_x = b.open_x;
  s.inlet_u.assign(std::size_t(b.n[1]) * b.n[2], {0.02, 0, 0});
  s.rho_out = 1.0;
  return s;
}

/// Post-collision populations f̃* = f* − w of every box node, Q arrays (the checkpoint layout).
template <class L>
void reference_step(const Box& b, const SolverSetup& s, std::vector<double>& P) {
  constexpr int Q = L::Q;
  const Index nb = b.size();
  std::vector<double> N(P.size(), 0.0);
  const Trt trt = Trt::from_tau_magic(s.tau, s.magic);
  for (int k = 0; k < b.n[2]; ++k)
    for (int j = 0; j < b.n[1]; ++j)
      for (int i = 0; i < b.n[0]; ++i) {
        const Index x = b.at(i, j, k);
        if (b.solid[x]) continue;
        double f[Q], fo[Q];
        for (int q = 0; q < Q; ++q) {
          int w[3] = {i - L::c[q][0], j - L::c[q][1], k - L::c[q][2]};
          bool wall = false, open = false;
          for (int a = 0; a < L::D; ++a) {
            if (w[a] >= 0 && w[a] < b.n[a]) continue;
            if (b.periodic[a])
              w[a] = (w[a] + b.n[a]) % b.n[a];
            else if (a == 0 && b.open_x)
              open = true;
            else
              wall = true;
          }
          if (open) {
            f[q] = 0;  // an open end node: its populations are replaced below
          } else if (wall || b.solid[b.at(w[0], w[1], w[2])]) {
            f[q] = P[std::size_t(L::opp[q] * nb + x)];  // halfway bounce-back
          } else {
            f[q] = P[std::size_t(q * nb + b.at(w[0], w[1], w[2]))];
          }
        }
        const Feature kF = s.force ? Feature::kForce : Feature::kPlain;
        if (kF == Feature::kForce)
          collide<L, Trt, Feature::kForce>(f, fo, trt, s.G.data(), PorousCell<double>{});
        else
          collide<L, Trt, Feature::kPlain>(f, fo, trt, s.G.data(), PorousCell<double>{});
        for (int q = 0; q < Q; ++q) N[std::size_t(q * nb + x)] = fo[q];
      }
  if (b.open_x)
    for (int k = 0; k < b.n[2]; ++k)
      for (int j = 0; j < b.n[1]; ++j)
        for (const bool in : {true, false}) {
          const int i = in ? 0 : b.n[0] - 1, ii = in ? 1 : b.n[0] - 2;
          if (b.solid[b.at(i, j, k)]) continue;
          double f1[Q], fb[Q];
          for (int q = 0; q < Q; ++q) f1[q] = N[std::size_t(q * nb + b.at(ii, j, k))] + L::w[q];
          const auto u = s.inlet_u[std::size_t(j + b.n[1] * k)];
          neq_extrapolation<L>(f1, s.G.data(), in, u.data(), s.rho_out, fb);
          for (int q = 0; q < Q; ++q) N[std::size_t(q * nb + b.at(i, j, k))] = fb[q] - L::w[q];
        }
  P.swap(N);
}

/// Largest |difference| of the post-collision populations over the fluid nodes.
template <class L>
double max_diff(const Box& b, const std::vector<double>& a, const std::vector<double>& r) {
  double d = 0;
  const Index nb = b.size();
  for (int q = 0; q < L::Q; ++q)
    for (Index x = 0; x < nb; ++x)
      if (!b.solid[x]) d = std::max(d, std::abs(a[std::size_t(q * nb + x)] - r[q * nb + x]));
  return d;
}

template <class L>
void check_against_reference(bool open_x) {
  // 40 × 30 × 28 = 33 600 nodes: above the solver's threshold for a parallel sweep
  const Box b = make_box<L>(open_x, 40, 30, L::D == 3 ? 28 : 1);
  const SolverSetup s = setup_of<L>(b);
  auto solver = make_solver<L, double>(s);
  // a non-trivial start: a shear wave on the rest state
  solver->initialize([&](int, int j, int k, double& rho, double* u) {
    rho = 1.0 + 1e-3 * std::sin(0.3 * j + 0.2 * k);
    u[0] = 0.01 * std::cos(0.2 * j);
    u[1] = 0.004 * std::sin(0.25 * k);
    u[2] = 0;
  });
  std::vector<double> ref, got;
  solver->save_populations(ref);
  // Both sides are double and run the same collision; they could differ only where the
  // compiler contracts a·b + c into one FMA in the SIMD kernel and not in this scalar copy (or
  // the reverse): a few ulps of f̃ ~ 1e-2 per step, ≤ 1e-17 each (measured: 0, bitwise the
  // same, with GCC -O3 -march=native). 1e-14 after 41 steps leaves room for that and fails on
  // any streaming error, which moves populations by ~1e-3 (a wrong storage's fill lists:
  // 2e-3 to 7e-3).
  for (int step = 1; step <= 41; ++step) {
    solver->step();
    reference_step<L>(b, s, ref);
    if (step % 2 == 1 || step == 40) {
      solver->save_populations(got);
      ASSERT_LT(max_diff<L>(b, got, ref), 1e-14) << "step " << step;
    }
  }
  // the state moved: the reference is not trivially at rest
  double moving = 0;
  for (double v : ref) moving = std::max(moving, std::abs(v));
  EXPECT_GT(moving, 1e-3);
}

TEST(FluidSolver, AaPatternMatchesTwoLatticeReferenceD2Q9Periodic) {
  check_against_reference<lattice::D2Q9>(false);
}
TEST(FluidSolver, AaPatternMatchesTwoLatticeReferenceD2Q9Open) {
  check_against_reference<lattice::D2Q9>(true);
}
TEST(FluidSolver, AaPatternMatchesTwoLatticeReferenceD3Q19Periodic) {
  check_against_reference<lattice::D3Q19>(false);
}
TEST(FluidSolver, AaPatternMatchesTwoLatticeReferenceD3Q19Open) {
  check_against_reference<lattice::D3Q19>(true);
}

/// A checkpoint taken after an odd number of steps (the pushed storage) loads into a fresh
/// solver (the swapped storage) and goes on bitwise as the uninterrupted run; 1 and 2 threads
/// give the same bits.
TEST(FluidSolver, CheckpointInEitherStorageAndThreadCountKeepTheBits) {
  using L = lattice::D3Q19;
  const Box b = make_box<L>(true, 40, 30, 28);
  const SolverSetup s = setup_of<L>(b);
  const auto init = [](int i, int j, int, double& rho, double* u) {
    rho = 1.0;
    u[0] = 0.01 + 0.001 * std::sin(0.3 * i + 0.2 * j);
    u[1] = u[2] = 0;
  };
  const int threads = omp_get_max_threads();
  std::uint64_t fp[2] = {0, 0};
  for (int t : {1, 2}) {
    omp_set_num_threads(t);
    auto a = make_solver<L, double>(s);
    a->initialize(init);
    for (int n = 0; n < 7; ++n) a->step();
    std::vector<double> f;
    a->save_populations(f);
    auto c = make_solver<L, double>(s);
    c->load_populations(f);
    for (int n = 0; n < 6; ++n) {
      a->step();
      c->step();
    }
    EXPECT_EQ(a->fingerprint(), c->fingerprint()) << t << " threads";
    fp[t - 1] = a->fingerprint();
  }
  omp_set_num_threads(threads);
  EXPECT_EQ(fp[0], fp[1]);
}

}  // namespace
}  // namespace lbdem::fluid
