#include "lbdem/scene/progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

namespace lbdem::scene {

namespace {
std::string hms(double s) {
  if (!(s >= 0) || s > 1e8) return "--:--:--";
  const long t = static_cast<long>(s + 0.5);
  return fmt::format("{:02d}:{:02d}:{:02d}", t / 3600, (t / 60) % 60, t % 60);
}
}  // namespace

Progress::Progress(bool enabled, long total_steps)
    : enabled_(enabled), tty_(isatty(fileno(stderr)) != 0), total_(total_steps) {}

std::string Progress::format_line(long step, long total, double t_s, double wall_s,
                                  double cell_updates, const std::string& note) {
  const double eta = step > 0 ? wall_s * double(total - step) / double(step) : -1;
  std::string line = fmt::format("step {}/{} ({:.1f}%)  t = {:.4g} s  wall {}  ETA {}", step, total,
                                 100.0 * double(step) / double(total), t_s, hms(wall_s), hms(eta));
  if (cell_updates > 0 && wall_s > 0)
    line += fmt::format("  {:.1f} MLUPS", cell_updates / wall_s / 1e6);
  if (!note.empty()) line += "  " + note;
  return line;
}

void Progress::update(long step, double t_s, double wall_s, double cell_updates,
                      const std::string& note) {
  if (!enabled_) return;
  const bool last = step == total_;
  const double interval = tty_ ? 0.2 : 5.0;
  if (!last && wall_s - last_print_ < interval) return;
  last_print_ = wall_s;
  const std::string line = format_line(step, total_, t_s, wall_s, cell_updates, note);
  if (tty_)
    fmt::print(stderr, "\r{:<100}", line);
  else
    fmt::print(stderr, "{}\n", line);
  std::fflush(stderr);
  printed_ = true;
}

void Progress::finish() {
  if (enabled_ && tty_ && printed_) fmt::print(stderr, "\n");
  printed_ = false;
}

}  // namespace lbdem::scene
