// The analysis module on a real scene through the production loop (physics.md §7): a 2D
// periodic channel (H = 0.25 mm, L = 2H, 50 nodes across) with the steady one-way LBM Poiseuille
// flow of the paper's U = 2.9167 mm/s and 200 non-adhesive particles. Every analysis step (every
// loop step) the test also samples the particles itself, so each profile bin is checked against
// an analytic reference built from the very samples the module averaged:
//   - fluid profile: the mean of the LBM u_x over the nodes of a bin against the mean of the
//     exact parabola over the same nodes, within the fluid's own nodal error (linf_error·u_max
//     of the fluid's results: a mean is never further off than the largest nodal error);
//   - particle profile: particles follow the flow (Stokes number τ_pU/H = 1.7e-4) and see the
//     LBM field through the 4-point kernel, so v_x → Σ_j W_j u_j: the reference per bin is the
//     mean over the samples of the kernel interpolation of the exact parabola at each particle's
//     y (the kernel's own error, largest at the wall where its stencil is cut, is then part of
//     the reference and not of the tolerance). Tolerance per bin: the fluid error (W_j ≥ 0,
//     Σ W_j = 1) + the mean |v_y| of the bin's samples (contacts are the only source of v − u in
//     a straight channel and perturb v_x and v_y alike, relaxing with τ_p) + τ_p·max|u'|·mean
//     |v_y| (the Stokes lag of a particle crossing streamlines);
//   - and against the analytic profile itself: |v̄ − u(y_c)| ≤ the largest |u_k(y) − u(y_c)|
//     over the bin's reachable y (kernel error + variation of u within the bin) + the above;
//   - N_tot = the particle count (periodic x), U = the mean of the steady field.
// The thread count changes no byte of any table (1 vs 2 threads on a short adhesive channel).
#include <gtest/gtest.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "../validation_line.hpp"
#include "lbdem/dem/particle_module.hpp"
#include "lbdem/scene/deck.hpp"
#include "lbdem/scene/simulation.hpp"

namespace {

namespace fs = std::filesystem;
using namespace lbdem;

constexpr double kH = 0.25e-3, kMu = 1e-3, kU = 2.9167e-3;
constexpr double kG = 12 * kMu * kU / (kH * kH);  // N/m³, body force of mean velocity U
constexpr int kCells = 50, kBins = 40;
constexpr double kDx = kH / kCells;
constexpr double kD = 10e-6, kRhoP = 2600;
constexpr double kTauP = kRhoP * kD * kD / (18 * kMu);

double poiseuille(double y) {
  return kG / (2 * kMu) * y * (kH - y);
}

/// Peskin's 4-point function, transcribed independently of the code (physics.md §5.5).
double peskin4(double r) {
  const double a = std::abs(r);
  if (a <= 1) return (3 - 2 * a + std::sqrt(1 + 4 * a - 4 * a * a)) / 8;
  if (a < 2) return (5 - 2 * a - std::sqrt(-7 + 12 * a - 4 * a * a)) / 8;
  return 0;
}

/// The 4-point interpolation of the exact nodal profile at height y: nodes y_j = (j + ½)dx,
/// nodes beyond the walls dropped and the weights renormalised (the coupling's rule).
double kernel_interpolated(double y) {
  const double xi = y / kDx;
  const int j0 = int(std::floor(xi - 0.5)) - 1;
  double s = 0, w = 0;
  for (int j = j0; j < j0 + 4; ++j) {
    if (j < 0 || j >= kCells) continue;
    const double wj = peskin4(xi - (j + 0.5));
    s += wj * poiseuille((j + 0.5) * kDx), w += wj;
  }
  return s / w;
}

std::string channel_deck(int particles, double gamma, const std::string& analysis) {
  return fmt::format(R"(
[simulation]
dimension = 2
steps = 1
[geometry]
shape = "channel"
length = {L:.17g}
height = {H:.17g}
periodic = ["x"]
cells_across = {n}
[fluid]
tau = 0.8
collision = "trt"
body_force = [{G:.17g}, 0.0]
initial = "developed"
[particles]
diameter = {d:.17g}
density = {rp:.17g}
surface_energy = {gamma:.17g}
[particles.walls]
freeze = false
adhesion = false
[particles.init]
mode = "random"
count = {np}
[coupling]
mode = "one_way"
fluid_field = "steady"
interval = "1"          # the profiles sampled every fluid step
initial_velocity = "fluid"
stress_forces = false
[analysis]
planes = [0.5, 1.0, 1.5]
fluid_profile_at = 1.0
{analysis}
)",
                     fmt::arg("L", 2 * kH), fmt::arg("H", kH), fmt::arg("n", kCells),
                     fmt::arg("G", kG), fmt::arg("d", kD), fmt::arg("rp", kRhoP),
                     fmt::arg("gamma", gamma), fmt::arg("np", particles),
                     fmt::arg("analysis", analysis));
}

std::string read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("lbdem_vanalysis_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// profiles.csv as columns by name.
std::map<std::string, std::vector<double>> read_csv(const fs::path& p) {
  std::ifstream f(p);
  std::string line, v;
  std::getline(f, line);
  std::vector<std::string> names;
  std::istringstream h(line);
  while (std::getline(h, v, ',')) names.push_back(v);
  std::map<std::string, std::vector<double>> cols;
  while (std::getline(f, line)) {
    std::istringstream r(line);
    for (std::size_t c = 0; c < names.size() && std::getline(r, v, ','); ++c)
      cols[names[c]].push_back(v == "nan" ? std::nan("") : std::stod(v));
  }
  return cols;
}

std::map<std::string, double> results(const scene::Scene& s) {
  scene::NamedValues out;
  for (scene::Module* m : s.all()) m->results(out);
  return {out.begin(), out.end()};
}

TEST(AnalysisChannel, ProfilesMatchPoiseuilleInEveryBin) {
  omp_set_num_threads(1);
  const int np = 200;
  const long steps = 1500;  // 3.75 ms = 260 τ_p
  const auto deck =
      scene::Deck::from_string(channel_deck(np, 0.0, ""), scene::full_schema(), {}, "<test>");
  scene::Scene s = scene::build_scene(deck);
  const fs::path dir = fresh_dir("channel");
  s.analysis->set_output_dir(dir);
  const auto t0 = std::chrono::steady_clock::now();
  s.initialize();
  auto& pm = dynamic_cast<dem::ParticleModule&>(*s.particles);
  const dem::ParticleStore& p = pm.solver().particles();
  // the test's own samples, at the module's analysis steps (every loop step, and t = 0)
  std::vector<double> ref(kBins, 0), vy(kBins, 0);
  std::vector<long> cnt(kBins, 0);
  std::vector<double> ymin(kBins, kH), ymax(kBins, 0);
  auto take = [&]() {
    for (std::size_t i = 0; i < p.size(); ++i) {
      const int b = std::min(kBins - 1, int(p.y[i] / kH * kBins));
      ref[b] += kernel_interpolated(p.y[i]);
      vy[b] += std::abs(p.vy[i]);
      ++cnt[b];
      ymin[b] = std::min(ymin[b], p.y[i]), ymax[b] = std::max(ymax[b], p.y[i]);
    }
  };
  take();
  double analysis_s = 0;
  for (long k = 0; k < steps; ++k) {
    for (scene::Module* m : s.all()) m->pre_step();
    for (long q = 0; q < s.n_sub; ++q) s.particles->step();
    s.coupling->step();
    s.fluid->step();
    for (scene::Module* m : s.all()) m->post_step();
    const auto a0 = std::chrono::steady_clock::now();
    s.analysis->step();
    analysis_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - a0).count();
    take();
  }
  s.analysis->finish();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto r = results(s);
  const double umax = poiseuille(0.5 * kH), fluid_err = r["linf_error"] * umax;
  ASSERT_GT(r["linf_error"], 0);
  EXPECT_LT(r["linf_error"], 1e-4) << "the steady TRT field is near-exact Poiseuille";
  EXPECT_EQ(r["analysis_n_tot"], double(np));
  EXPECT_EQ(r["analysis_n_tot_mean"], double(np));
  // U: the mean u_x of the steady field over the nodes = the nodal mean of the parabola
  double unodes = 0;
  for (int j = 0; j < kCells; ++j) unodes += poiseuille((j + 0.5) * kDx) / kCells;
  EXPECT_NEAR(r["analysis_U"], unodes, fluid_err);

  auto c = read_csv(dir / "profiles.csv");
  ASSERT_EQ(c["bin"].size(), std::size_t(kBins));
  double worst_fluid = 0, worst_part = 0, worst_abs = 0;
  int checked = 0;
  for (int b = 0; b < kBins; ++b) {
    // fluid: nodes of this bin
    double s_ref = 0;
    int n_nodes = 0;
    for (int j = 0; j < kCells; ++j) {
      const double y = (j + 0.5) * kDx;
      if (std::min(kBins - 1, int(y / kH * kBins)) != b) continue;
      s_ref += poiseuille(y), ++n_nodes;
    }
    if (n_nodes) {
      const double e = std::abs(c["fluid_ux"][b] - s_ref / n_nodes);
      worst_fluid = std::max(worst_fluid, e / kU);
      EXPECT_LE(e, fluid_err * (1 + 1e-9) + 1e-12 * kU) << "fluid, bin " << b;
      EXPECT_EQ(c["fluid_samples"][b], double(n_nodes * 2 * kCells) * double(steps + 1));
    }
    // particles
    EXPECT_EQ(c["particle_samples"][b], double(cnt[b])) << "bin " << b;
    if (cnt[b] == 0) continue;
    ++checked;
    const double vbar = c["particle_vx"][b], refb = ref[b] / cnt[b], vyb = vy[b] / cnt[b];
    const double yc = (b + 0.5) * kH / kBins;
    const double slope =
        kG / (2 * kMu) *
        std::max(std::abs(kH - 2 * (b * kH / kBins)), std::abs(kH - 2 * ((b + 1) * kH / kBins)));
    const double tol = fluid_err + vyb + kTauP * slope * vyb + 1e-9 * kU;
    worst_part = std::max(worst_part, std::abs(vbar - refb) / kU);
    EXPECT_LE(std::abs(vbar - refb), tol)
        << "bin " << b << ": v̄ = " << vbar << ", reference " << refb << ", mean |v_y| " << vyb;
    // against the analytic profile at the bin centre: the kernel error and the variation of u
    // over the y the bin's particles reached
    double spread = 0;
    for (int q = 0; q <= 64; ++q) {
      const double y = ymin[b] + (ymax[b] - ymin[b]) * q / 64.0;
      spread = std::max(spread, std::abs(kernel_interpolated(y) - poiseuille(yc)));
    }
    worst_abs = std::max(worst_abs, std::abs(vbar - poiseuille(yc)) / kU);
    EXPECT_LE(std::abs(vbar - poiseuille(yc)), spread + tol) << "bin " << b;
  }
  EXPECT_GE(checked, 36) << "particles in nearly every bin (the two wall bins are out of reach)";
  const double ns = 1e9 * analysis_s / (double(np) * double(steps));
  lbdem::test::print_validation(
      "analysis_channel_particle_profile", worst_part, wall,
      fmt::format("bins_checked={} worst_fluid_rel={:.3g} worst_vs_centre_rel={:.3g} "
                  "analysis_ns_per_particle_step={:.4g} module_ns_per_particle={:.4g} "
                  "fluid_ns_per_node={:.4g}",
                  checked, worst_fluid, worst_abs, ns, r["analysis_ns_per_particle"],
                  r["analysis_fluid_ns_per_node"]));
  fs::remove_all(dir);
}

TEST(AnalysisChannel, TablesDoNotDependOnThreadCount) {
  // A short adhesive variant stepped by the fluid every step (lbm): every table byte for byte
  // equal with 1 and 2 OpenMP threads. 400 particles (area fraction 0.25: near neighbours touch
  // within the 150 steps; with the earlier 60 no aggregate formed and aggregates.csv compared
  // zeros): asserted that aggregates formed and crossings were counted, and that the 2-thread run
  // had a team of 2.
  std::string text[2];
  double max_aggregates[2] = {0, 0}, crossings[2] = {0, 0};
  const auto t0 = std::chrono::steady_clock::now();
  for (int th : {1, 2}) {
    omp_set_num_threads(th);
    auto deck = scene::Deck::from_string(
        channel_deck(400, 2e-4, "every = 5e-6\n"), scene::full_schema(),
        {"coupling.fluid_field=\"lbm\"", "simulation.steps=150", "fluid.body_force=[2800.0, 0.0]"},
        "<test>");
    scene::Scene s = scene::build_scene(deck);
    const fs::path d = fresh_dir("threads" + std::to_string(th));
    s.analysis->set_output_dir(d);
    s.initialize();
    for (long k = 0; k < 150; ++k) s.step();
    s.analysis->finish();
    EXPECT_EQ(lbdem::test::openmp_team(), th) << "the " << th << "-thread run had another team";
    // Equal tables mean something only if they hold events: aggregates formed and crossed.
    auto ag = read_csv(d / "aggregates.csv"), cr = read_csv(d / "crossings.csv");
    ASSERT_GT(ag["aggregates"].size(), 1u);
    max_aggregates[th - 1] = *std::max_element(ag["aggregates"].begin(), ag["aggregates"].end());
    for (std::size_t q = 0; q < cr["count"].size(); ++q)
      crossings[th - 1] += std::abs(cr["count"][q]) + cr["backward"][q];
    for (const char* t :
         {"aggregates.csv", "crossings.csv", "profiles.csv", "pressure.csv", "fluid_profile.csv"})
      text[th - 1] += read(d / t);
    fs::remove_all(d);
  }
  omp_set_num_threads(1);
  EXPECT_FALSE(text[0].empty());
  EXPECT_GT(max_aggregates[0], 0) << "no aggregate formed: the tables compare headers";
  EXPECT_GT(crossings[0], 0) << "nothing crossed a plane: crossings.csv compares zeros";
  EXPECT_EQ(text[0], text[1]);
  lbdem::test::print_validation(
      "analysis_channel_tables_threads", text[0] == text[1] ? 0.0 : 1.0,
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(),
      fmt::format("max_aggregates={:.0f} crossings={:.0f} threads=1,2", max_aggregates[0],
                  crossings[0]));
}

}  // namespace
