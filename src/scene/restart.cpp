// Restart checks (restart.hpp): the deck fingerprint stored in a checkpoint, the refusal of a
// checkpoint written by another deck, `lbdem check --restart`, and the SIGINT/SIGTERM flag.
#include "restart.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <memory>
#include <sstream>
#include <vector>

#include "lbdem/core/stop.hpp"
#include "lbdem/io/checkpoint.hpp"
#include "lbdem/scene/simulation.hpp"

namespace lbdem::scene {

namespace {

/// Keys a restart may change: the run's length, what is written, and the multi-rate switches
/// (how the particle sub-steps are integrated, not the model: docs/dem.md).
bool restart_may_change(const std::string& key) {
  // (analysis.crossing_events only adds a table: a restart that switches it on records the
  // crossings from there, one that switches it off drops the rows)
  return key == "simulation.end_time" || key == "simulation.steps" ||
         key.rfind("output.", 0) == 0 || key == "particles.time_step.multirate" ||
         key == "particles.time_step.implicit_aggregates" || key == "analysis.crossing_events";
}

/// Keys added after checkpoints were first written, with the value that reproduces what the
/// older binary did: a checkpoint without the key continues when the deck sets that value.
const char* legacy_value(const std::string& key) {
  if (key == "particles.contact.locate_events") return "false";
  if (key == "particles.contact.damping_velocity") return "\"half_step\"";
  if (key == "coupling.drag_update") return "\"sub_step\"";
  if (key == "coupling.interval") return "\"1\"";
  return nullptr;
}

std::string value_text(const Deck& d, const KeySpec& k) {
  switch (k.type) {
    case ValueType::kReal:
      return json_number(d.real(k.key));
    case ValueType::kInt:
      return std::to_string(d.integer(k.key));
    case ValueType::kBool:
      return d.boolean(k.key) ? "true" : "false";
    case ValueType::kString:
      return json_quote(d.string(k.key));
    case ValueType::kRealList: {
      std::string out = "[";
      for (double v : d.reals(k.key)) out += (out.size() > 1 ? ", " : "") + json_number(v);
      return out + "]";
    }
    case ValueType::kStringList: {
      std::string out = "[";
      for (const auto& v : d.strings(k.key)) out += (out.size() > 1 ? ", " : "") + json_quote(v);
      return out + "]";
    }
  }
  return {};
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

/// "key = value" → key (a table line "[name] present" → "[name]").
std::string line_key(const std::string& l) {
  const auto eq = l.find(" = ");
  if (eq != std::string::npos) return l.substr(0, eq);
  return l.substr(0, l.find(' '));
}

std::string hex(std::uint64_t v) {
  return fmt::format("{:016x}", v);
}

/// What the handler writes over run.json when a second signal ends the process: prepared
/// beforehand (the handler only calls async-signal-safe open/write/rename). One per run, kept
/// until exit (the handler may be reading the previous one).
struct KillRecord {
  std::string path, tmp, text;
};
std::atomic<const KillRecord*> g_kill_record{nullptr};

extern "C" void on_stop_signal(int signo) {
  if (stop_signal() == 0) {  // the first: the loop stops after its step
    set_stop_signal(signo);
    return;
  }
  // The second: the user does not want to wait. run.json says so; then the default action.
  if (const KillRecord* k = g_kill_record.load()) {
    const int fd = ::open(k->tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd >= 0) {
      std::size_t done = 0;
      while (done < k->text.size()) {
        const ssize_t n = ::write(fd, k->text.data() + done, k->text.size() - done);
        if (n <= 0) break;
        done += static_cast<std::size_t>(n);
      }
      ::close(fd);
      if (done == k->text.size())
        ::rename(k->tmp.c_str(), k->path.c_str());
      else
        ::unlink(k->tmp.c_str());
    }
  }
  std::signal(signo, SIG_DFL);
  std::raise(signo);
}

}  // namespace

std::string deck_physics(const Deck& deck) {
  std::string out;
  for (const TableSpec& t : deck.schema().tables())
    if (t.optional && t.name != "output")
      out += fmt::format("[{}] {}\n", t.name, deck.has(t.name) ? "present" : "absent");
  for (const KeySpec& k : deck.schema().keys())
    if (!restart_may_change(k.key) && deck.has_value(k.key))
      out += k.key + " = " + value_text(deck, k) + "\n";
  return out;
}

namespace detail {

void put_meta(io::State& s, const Deck& deck) {
  const std::string phys = deck_physics(deck);
  s.put_string("meta/deck_physics", phys);
  s.put_string("meta/deck_fingerprint", hex(io::checksum64(phys.data(), phys.size())));
  s.put_string("meta/deck_resolved", deck.to_toml());
  s.put_string("meta/deck_source", deck.source().string());
  s.put_string("meta/lbdem_version", LBDEM_VERSION);
}

void check_meta(const io::State& s, const Deck& deck, const std::filesystem::path& file) {
  const std::string where = "checkpoint '" + file.string() + "'";
  if (!s.has("meta/deck_physics") || !s.has("loop/step"))
    throw io::StateError(where +
                         " has no meta/deck_physics or loop/step entry: not written by "
                         "lbdem run");
  const std::string was = s.string("meta/deck_physics");
  const std::string now = deck_physics(deck);
  if (was == now) return;
  // Name what differs, key by key (at most a few lines of them).
  std::vector<std::string> a = lines(was), b = lines(now), diff;
  auto find = [](const std::vector<std::string>& v, const std::string& key) -> std::string {
    for (const auto& l : v)
      if (line_key(l) == key) return l;
    return {};
  };
  std::vector<std::string> keys;
  for (const auto* v : {&a, &b})
    for (const auto& l : *v) {
      const std::string k = line_key(l);
      if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
    }
  for (const auto& k : keys) {
    const std::string la = find(a, k), lb = find(b, k);
    if (la == lb) continue;
    auto value = [&](const std::string& l) {  // "key = value" or "[table] present"
      if (l.empty()) return std::string("no value");
      return l.compare(k.size(), 3, " = ") == 0 ? l.substr(k.size() + 3) : l.substr(k.size() + 1);
    };
    const char* legacy = legacy_value(k);
    if (la.empty() && legacy && value(lb) == legacy) continue;
    // coupling.interval: a checkpoint's auto continues with the count auto chose then (its
    // loop step, which check_loop_step compares with this deck's)
    if (k == "coupling.interval" && value(la) == "\"auto\"" && value(lb) != "\"auto\"") continue;
    if (la.empty() && legacy) {
      std::string bare = legacy;
      bare.erase(std::remove(bare.begin(), bare.end(), '"'), bare.end());
      diff.push_back(
          fmt::format("  {}: checkpoint has no value (written before the key; "
                      "--set {}={} continues it as written), this deck {}",
                      k, k, bare, value(lb)));
      continue;
    }
    diff.push_back(fmt::format("  {}: checkpoint has {}, this deck {}", k, value(la), value(lb)));
  }
  if (diff.empty()) return;  // only keys added since, at the values of the older binary
  std::string list;
  for (std::size_t i = 0; i < diff.size() && i < 12; ++i) list += "\n" + diff[i];
  if (diff.size() > 12) list += fmt::format("\n  ... and {} more", diff.size() - 12);
  throw io::StateError(where + " was written by another deck (" +
                       (s.has("meta/deck_source") ? s.string("meta/deck_source") : "?") +
                       "): a restart may change only simulation.end_time, simulation.steps, "
                       "particles.time_step.multirate, particles.time_step.implicit_aggregates, "
                       "analysis.crossing_events and the [output] table; these differ:" +
                       list);
}

long checkpoint_step(const io::State& s) {
  return static_cast<long>(s.integer("loop/step"));
}

void check_loop_step(const io::State& s, const Scene& scene, const std::filesystem::path& file) {
  const long step = checkpoint_step(s);
  if (step <= 0 || !s.has("loop/time")) return;
  const double dt_ck = s.get<double>("loop/time", 1)[0] / double(step);
  if (std::abs(dt_ck - scene.dt) <= 1e-9 * scene.dt) return;
  const long iv = scene.coupling ? scene.coupling->loop_interval() : 1;
  const double fluid_dt = scene.dt / double(iv);
  const long was = std::lround(dt_ck / fluid_dt);
  throw io::StateError(fmt::format(
      "checkpoint '{}' was written with a loop step of {:.6g} s ({} fluid steps), this deck's is "
      "{:.6g} s ({} fluid steps{}); --set coupling.interval={} continues "
      "it as written",
      file.string(), dt_ck, was, scene.dt, iv,
      scene.coupling ? "; coupling.interval = auto takes several over a live fluid with "
                       "drag_update = \"fluid_step\""
                     : "",
      was));
}

StopSignals::StopSignals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  // SA_RESTART: interrupted writes continue, the loop looks at the flag. A second signal ends
  // the process at once by the default action (a user who does not want to wait for the step
  // and the checkpoint presses Ctrl-C twice), after run.json says so. Installed whatever the
  // inherited disposition: a background job started with SIGINT ignored still stops on it.
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, &old_int_);
  sigaction(SIGTERM, &sa, &old_term_);
  // Nested in an outer one (lbdem run installs it before it reads the deck): a signal that
  // arrived since is kept; else a fresh flag.
  if (old_int_.sa_handler != on_stop_signal) set_stop_signal(0);
}

StopSignals::~StopSignals() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
  g_kill_record.store(nullptr);
}

void set_kill_record(const std::filesystem::path& run_json, std::string text) {
  if (text.empty()) {
    g_kill_record.store(nullptr);
    return;
  }
  const std::string tmp =
      (run_json.parent_path() / fmt::format(".{}.tmp.{}", run_json.filename().string(), ::getpid()))
          .string();
  // Kept for the life of the process (the handler may be reading an earlier one): owned here,
  // so nothing leaks, and freed at exit after the last run.
  static std::vector<std::unique_ptr<KillRecord>> records;
  records.push_back(
      std::make_unique<KillRecord>(KillRecord{run_json.string(), tmp, std::move(text)}));
  g_kill_record.store(records.back().get());
}

int StopSignals::received() {
  return stop_signal();
}

}  // namespace detail

struct SignalScope::Impl {
  detail::StopSignals signals;
};

SignalScope::SignalScope() : impl_(std::make_unique<Impl>()) {}
SignalScope::~SignalScope() = default;

std::string restart_mismatch(const Deck& deck, const std::filesystem::path& checkpoint) {
  try {
    const io::State s = io::read_checkpoint(checkpoint);
    detail::check_meta(s, deck, checkpoint);
    const Scene scene = build_scene(deck);
    detail::check_loop_step(s, scene, checkpoint);
    const long step = detail::checkpoint_step(s);
    if (step > scene.steps)
      return fmt::format(
          "checkpoint '{}' is at step {} (t = {:.6g} s), beyond this deck's end ({} steps, "
          "t = {:.6g} s): raise simulation.end_time or simulation.steps",
          checkpoint.string(), step, double(step) * scene.dt, scene.steps,
          double(scene.steps) * scene.dt);
  } catch (const io::StateError& e) {
    return e.what();
  }
  return {};
}

}  // namespace lbdem::scene
