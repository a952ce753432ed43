// Mass conservation in closed and periodic domains, and bitwise thread independence.
#include <gtest/gtest.h>

#include "fluid_case.hpp"

namespace lbdem::fluid::testing {
namespace {

// A closed box (walls on every side) with a body force: the flow runs into the walls and
// builds a pressure gradient; halfway bounce-back and the collision conserve mass exactly.
const char* kClosedBox2d = R"(
[simulation]
dimension = 2
steps = 10000
[geometry]
shape = "box"
length = 1.0e-3
height = 1.0e-3
cells_across = 32
[fluid]
tau = 0.7
body_force = [2.0e3, 1.0e3]
)";

const char* kClosedBox3d = R"(
[simulation]
dimension = 3
steps = 2000
[geometry]
shape = "box"
length = 1.0e-3
height = 1.0e-3
width = 1.0e-3
cells_across = 16
[fluid]
tau = 0.7
collision = "bgk"
body_force = [2.0e2, 1.0e2, -5.0e1]
)";

TEST(FluidValidation, MassConservedClosedAndPeriodic) {
  struct Case {
    std::string name;
    scene::Deck deck;
  };
  std::vector<Case> cases;
  cases.push_back({"closed_box_2d", scene::Deck::from_string(kClosedBox2d, scene::full_schema())});
  cases.push_back({"closed_box_3d", scene::Deck::from_string(kClosedBox3d, scene::full_schema())});
  cases.push_back({"periodic_taylor_green",
                   load("taylor_green_2d.toml", {"simulation.end_time=0.05"})});  // 2048 steps
  cases.push_back(
      {"periodic_pipe_bounce_back",
       load("pipe_3d.toml", {"fluid.walls=\"bounce_back\"", "simulation.end_time=0.02"})});
  for (auto& c : cases) {
    const auto r = run(c.deck);
    print_validation("mass_" + c.name, r["mass_drift"], r.wall_s, fmt::format("steps={}", r.steps));
    EXPECT_LE(r["mass_drift"], 1e-12) << c.name;
  }
}

TEST(FluidValidation, BitwiseSameWithOneAndTwoThreads) {
  // boxes above the solver's parallel threshold (32768 nodes), every boundary kind
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases{
      {"pipe_inlet_3d.toml", {"geometry.cells_across=32", "simulation.end_time=0.001"}},
      {"channel_inlet_2d.toml", {"geometry.cells_across=100", "simulation.end_time=0.0005"}},
      {"pipe_3d.toml",
       {"geometry.cells_across=48", "geometry.length=0.125e-3", "simulation.end_time=0.001"}},
      {"brinkman_2d.toml",
       {"geometry.cells_across=200", "geometry.length=0.25e-3", "porosity.region=\"band\"",
        "porosity.band=[0.0, 0.1e-3]", "porosity.forchheimer=0.5", "fluid.reference=\"none\"",
        "fluid.initial=\"rest\"", "simulation.end_time=0.00015"}},
      {"taylor_green_2d.toml",
       {"geometry.cells_across=256", "simulation.end_time=0.001", "fluid.precision=\"single\""}}};
  const int max_threads = omp_get_max_threads();
  for (const auto& [deck, over] : cases) {
    const auto r1 = run(deck, over, {.threads = 1});
    const auto r2 = run(deck, over, {.threads = 2});
    print_validation(
        "threads_bitwise_" + deck.substr(0, deck.find('.')),
        r1.fingerprint == r2.fingerprint ? 0.0 : 1.0, r1.wall_s + r2.wall_s,
        fmt::format("steps={} wall_1t={:.3f} wall_2t={:.3f}", r1.steps, r1.wall_s, r2.wall_s));
    EXPECT_EQ(r1.fingerprint, r2.fingerprint) << deck;
    EXPECT_GT(r1.steps, 0);
  }
  omp_set_num_threads(max_threads);
}

}  // namespace
}  // namespace lbdem::fluid::testing
