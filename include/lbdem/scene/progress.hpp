// The progress line: step, simulated time, wall time, ETA, the rate that matters for the scene,
// module notes. In place (carriage return) on a terminal; plain lines at most every few seconds
// otherwise. The rate: MLUPS for a fluid that is stepped; particle-steps per second and
// simulated time per wall hour when there are particles (both in a coupled scene).
#pragma once
#include <string>

namespace lbdem::scene {

struct Scene;

class Progress {
 public:
  Progress(bool enabled, long total_steps);
  /// Call once per loop step. With a scene, its particle updates of this step (particle-steps
  /// per module step × sub-steps) are counted even when the line is not printed.
  void update(long step, double t_s, double wall_s, double cell_updates, const std::string& note,
              const Scene* scene = nullptr);
  void finish();  ///< end the in-place line
  /// Particle-steps counted so far (sum over loop steps of particles × sub-steps).
  double particle_steps() const { return particle_steps_; }
  /// The end-of-run line: "N steps in W s (RATE)".
  std::string summary(long steps, double t_s, double wall_s, double cell_updates) const;
  /// The rate part of the line: "12.3 MLUPS", "1.23e+07 particle-steps/s  0.72 s sim/h", both,
  /// or "" when nothing is updated (exposed for tests).
  static std::string rate(double t_s, double wall_s, double cell_updates, double particle_steps);
  /// The line itself (exposed for tests).
  static std::string format_line(long step, long total, double t_s, double wall_s,
                                 double cell_updates, const std::string& note,
                                 double particle_steps = 0);

 private:
  bool enabled_, tty_;
  long total_;
  double last_print_ = -1e9;
  bool printed_ = false;
  double particle_steps_ = 0;
  long counted_step_ = 0;  ///< last loop step whose particle updates were counted
};

}  // namespace lbdem::scene
