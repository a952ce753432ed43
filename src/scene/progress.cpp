#include "lbdem/scene/progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

#include "lbdem/scene/simulation.hpp"

namespace lbdem::scene {

namespace {
std::string hms(double s) {
  if (!(s >= 0) || s > 1e8) return "--:--:--";
  const long t = static_cast<long>(s + 0.5);
  return fmt::format("{:02d}:{:02d}:{:02d}", t / 3600, (t / 60) % 60, t % 60);
}

/// Simulated time per wall hour with a unit a reader takes in at a glance.
std::string per_hour(double t_s, double wall_s) {
  const double r = t_s / wall_s * 3600;  // simulated s per wall hour
  if (r >= 1) return fmt::format("{:.3g} s", r);
  if (r >= 1e-3) return fmt::format("{:.3g} ms", 1e3 * r);
  return fmt::format("{:.3g} µs", 1e6 * r);
}
}  // namespace

Progress::Progress(bool enabled, long total_steps)
    : enabled_(enabled), tty_(isatty(fileno(stderr)) != 0), total_(total_steps) {}

std::string Progress::rate(double t_s, double wall_s, double cell_updates, double particle_steps) {
  if (!(wall_s > 0)) return {};
  std::string r;
  if (cell_updates > 0) r += fmt::format("{:.1f} MLUPS", cell_updates / wall_s / 1e6);
  if (particle_steps > 0) {
    if (!r.empty()) r += "  ";
    r += fmt::format("{:.3g} particle-steps/s  {} sim/h", particle_steps / wall_s,
                     per_hour(t_s, wall_s));
  }
  return r;
}

std::string Progress::format_line(long step, long total, double t_s, double wall_s,
                                  double cell_updates, const std::string& note,
                                  double particle_steps) {
  const double eta = step > 0 ? wall_s * double(total - step) / double(step) : -1;
  std::string line = fmt::format("step {}/{} ({:.1f}%)  t = {:.4g} s  wall {}  ETA {}", step, total,
                                 100.0 * double(step) / double(total), t_s, hms(wall_s), hms(eta));
  const std::string r = rate(t_s, wall_s, cell_updates, particle_steps);
  if (!r.empty()) line += "  " + r;
  if (!note.empty()) line += "  " + note;
  return line;
}

std::string Progress::summary(long steps, double t_s, double wall_s, double cell_updates) const {
  const std::string r = rate(t_s, wall_s, cell_updates, particle_steps_);
  return fmt::format("{} steps in {:.3f} s{}", steps, wall_s, r.empty() ? "" : " (" + r + ")");
}

void Progress::update(long step, double t_s, double wall_s, double cell_updates,
                      const std::string& note, const Scene* scene) {
  // Count this step's particle updates first: the line is printed only now and then, the
  // summary needs every step (particles are inserted and removed during a run).
  if (scene && scene->particles && step > counted_step_) {
    particle_steps_ += scene->particles->particle_updates_per_step() *
                       static_cast<double>(scene->n_sub) *
                       static_cast<double>(step - counted_step_);
    counted_step_ = step;
  }
  if (!enabled_) return;
  const bool last = step == total_;
  const double interval = tty_ ? 0.2 : 5.0;
  if (!last && wall_s - last_print_ < interval) return;
  last_print_ = wall_s;
  const std::string line =
      format_line(step, total_, t_s, wall_s, cell_updates, note, particle_steps_);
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
