// The progress line and the end-of-run summary report the rate that matters for the scene:
// MLUPS for a stepped fluid, particle-steps/s and simulated time per wall hour with particles.
#include <gtest/gtest.h>

#include "lbdem/scene/progress.hpp"

using lbdem::scene::Progress;

TEST(Progress, ParticleSceneShowsParticleStepsAndSimulatedTimePerHour) {
  // 640 particles × 1e5 steps in 4 s: 1.6e7 particle-steps/s; 5 ms simulated in 4 s is
  // 4.5 s per wall hour.
  const std::string r = Progress::rate(5e-3, 4.0, 0.0, 640.0 * 1e5);
  EXPECT_EQ(r, "1.6e+07 particle-steps/s  4.5 s sim/h");
  EXPECT_EQ(r.find("MLUPS"), std::string::npos);
}

TEST(Progress, FluidSceneShowsMlupsOnly) {
  // 1e6 nodes × 100 steps in 2 s: 50 MLUPS.
  EXPECT_EQ(Progress::rate(1e-2, 2.0, 1e8, 0.0), "50.0 MLUPS");
}

TEST(Progress, CoupledSceneShowsBoth) {
  // 3.6 ms simulated per 3600 s wall: 3.6 ms per wall hour.
  EXPECT_EQ(Progress::rate(3.6e-3, 3600.0, 3.6e11, 3.6e9),
            "100.0 MLUPS  1e+06 particle-steps/s  3.6 ms sim/h");
}

TEST(Progress, NothingToReportBeforeWallTime) {
  EXPECT_EQ(Progress::rate(0.0, 0.0, 1e6, 1e6), "");
  const std::string line = Progress::format_line(0, 10, 0.0, 0.0, 0.0, "N=5", 0.0);
  EXPECT_EQ(line.find("MLUPS"), std::string::npos);
  EXPECT_NE(line.find("N=5"), std::string::npos);
}

TEST(Progress, LineCarriesTheRate) {
  const std::string line = Progress::format_line(50, 100, 1e-3, 10.0, 0.0, "N=640", 6.4e7);
  EXPECT_NE(line.find("step 50/100 (50.0%)"), std::string::npos);
  EXPECT_NE(line.find("6.4e+06 particle-steps/s  360 ms sim/h"), std::string::npos) << line;
}
