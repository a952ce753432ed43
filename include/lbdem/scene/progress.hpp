// The progress line: step, simulated time, wall time, ETA, MLUPS, module notes.
// In place (carriage return) on a terminal; plain lines at most every few seconds otherwise.
#pragma once
#include <string>

namespace lbdem::scene {

class Progress {
 public:
  Progress(bool enabled, long total_steps);
  void update(long step, double t_s, double wall_s, double cell_updates, const std::string& note);
  void finish();  ///< end the in-place line
  /// The line itself (exposed for tests).
  static std::string format_line(long step, long total, double t_s, double wall_s,
                                 double cell_updates, const std::string& note);

 private:
  bool enabled_, tty_;
  long total_;
  double last_print_ = -1e9;
  bool printed_ = false;
};

}  // namespace lbdem::scene
