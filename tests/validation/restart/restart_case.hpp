// Restart harness: run a deck from inputs/ through `lbdem run`'s own code (scene::run) in a
// folder, and compare two runs bitwise: their final checkpoints entry by entry (every entry but
// the wall-clock times, "*wall_s"), and every other file of the run folders byte for byte
// (series.csv, run.pvd, the frames, the analysis tables) but run.json.
#pragma once
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "lbdem/core/error.hpp"
#include "lbdem/io/checkpoint.hpp"
#include "lbdem/io/state.hpp"
#include "lbdem/scene/deck.hpp"
#include "lbdem/scene/simulation.hpp"

namespace lbdem::restart_test {

namespace fs = std::filesystem;

inline fs::path input(const std::string& name) {
  return fs::path(LBDEM_SOURCE_DIR) / "inputs" / name;
}

/// A fresh folder under the system temp folder, removed afterwards.
class TempDir {
 public:
  explicit TempDir(const std::string& tag)
      : path_(fs::temp_directory_path() /
              fmt::format("lbdem_restart_{}_{}", tag, static_cast<long>(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  fs::path operator/(const std::string& s) const { return path_ / s; }

 private:
  fs::path path_;
};

/// One deck with its test settings (shortened, output intervals fixed so that the half run
/// writes on the same schedule as the full one).
struct Case {
  std::string deck;
  std::vector<std::string> sets;
};

struct RunResult {
  int rc = -1;
  double wall_s = 0;
};

/// `lbdem run DECK --set ... --set simulation.steps=N --threads T --out DIR [--restart F]`.
inline RunResult run(const Case& c, long steps, int threads, const fs::path& out,
                     const fs::path& restart = {}, long stop_after = -1,
                     const std::vector<std::string>& extra = {}) {
  std::vector<std::string> sets = c.sets;
  sets.push_back(fmt::format("simulation.steps={}", steps));
  sets.insert(sets.end(), extra.begin(), extra.end());
  const scene::Deck deck = scene::Deck::from_file(input(c.deck), scene::full_schema(), sets);
  scene::RunOptions o;
  o.out_dir = out;
  o.threads = threads;
  o.progress = false;
  o.restart = restart;
  o.stop_after_step = stop_after;
  const auto t0 = std::chrono::steady_clock::now();
  RunResult r;
  r.rc = scene::run(deck, o);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

inline std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Entries that differ between two checkpoints (wall-clock times excepted), "" when none.
inline std::string state_diff(const io::State& a, const io::State& b) {
  std::string out;
  int shown = 0;
  auto note = [&](const std::string& m) {
    if (shown++ < 8) out += "\n  " + m;
  };
  for (const auto& [name, ea] : a.entries()) {
    if (name.size() >= 6 && name.compare(name.size() - 6, 6, "wall_s") == 0) continue;
    const auto it = b.entries().find(name);
    if (it == b.entries().end()) {
      note(name + ": only in the first");
      continue;
    }
    const auto& eb = it->second;
    if (ea.index() != eb.index()) {
      note(name + ": another type");
      continue;
    }
    std::visit(
        [&](const auto& va) {
          using V = std::decay_t<decltype(va)>;
          const V& vb = std::get<V>(eb);
          if (va.size() != vb.size()) {
            note(fmt::format("{}: {} vs {} values", name, va.size(), vb.size()));
            return;
          }
          for (std::size_t i = 0; i < va.size(); ++i) {
            bool same;
            if constexpr (std::is_same_v<typename V::value_type, std::string>)
              same = va[i] == vb[i];
            else
              same = std::memcmp(&va[i], &vb[i], sizeof va[i]) == 0;
            if (!same) {
              if constexpr (std::is_same_v<typename V::value_type, std::string>)
                note(fmt::format("{}[{}]: strings differ", name, i));
              else
                note(fmt::format("{}[{}]: {} vs {} (and maybe more)", name, i, double(va[i]),
                                 double(vb[i])));
              return;
            }
          }
        },
        ea);
  }
  for (const auto& [name, eb] : b.entries())
    if (!a.has(name)) note(name + ": only in the second");
  if (shown > 8) out += fmt::format("\n  ... {} entries in all", shown);
  return out;
}

/// Files that differ between two run folders: every file of either folder (series.csv,
/// run.pvd, the frames, the analysis tables, deck.resolved.toml, anything else), byte for byte,
/// except the checkpoints (compared entry by entry by state_diff) and run.json (wall times, the
/// start step); also every file run.pvd of the first lists must be there ("" when none differ).
inline std::string output_diff(const fs::path& a, const fs::path& b) {
  std::string out;
  std::vector<std::string> files;
  auto add = [&](const std::string& f) {
    if (std::find(files.begin(), files.end(), f) == files.end()) files.push_back(f);
  };
  add("series.csv"), add("run.pvd");
  for (const fs::path& dir : {a, b})
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string f = e.path().filename().string();
      if (!e.is_regular_file() || f == "run.json" || f.ends_with(".h5")) continue;
      add(f);
    }
  const std::string pvd = read_file(a / "run.pvd");
  const std::regex file_attr("file=\"([^\"]+)\"");
  for (auto it = std::sregex_iterator(pvd.begin(), pvd.end(), file_attr);
       it != std::sregex_iterator(); ++it)
    add((*it)[1]);
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    if (!fs::exists(a / f) || !fs::exists(b / f)) {
      out += "\n  " + f + ": missing in " + (fs::exists(a / f) ? b : a).string();
      continue;
    }
    if (read_file(a / f) != read_file(b / f)) out += "\n  " + f + ": bytes differ";
  }
  return out;
}

/// The names output_diff compares (every file but run.json and the checkpoints).
inline std::size_t compared_files(const fs::path& a) {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(a)) {
    const std::string f = e.path().filename().string();
    n += e.is_regular_file() && f != "run.json" && !f.ends_with(".h5");
  }
  return n;
}

/// An integer of run.json's "timings" object ("start_step", "steps", "threads"); -1 if absent.
inline long run_json_timing(const fs::path& dir, const std::string& key) {
  const std::string j = read_file(dir / "run.json");
  const std::size_t t = j.find("\"timings\"");
  if (t == std::string::npos) return -1;
  std::smatch m;
  const std::string rest = j.substr(t, j.find('}', t) - t);
  if (!std::regex_search(rest, m, std::regex("\"" + key + "\": (-?[0-9]+)"))) return -1;
  return std::stol(m[1]);
}

/// Copy a run folder (the restart continues in a copy, so the half run stays as it was).
inline void copy_folder(const fs::path& from, const fs::path& to) {
  fs::remove_all(to);
  fs::copy(from, to, fs::copy_options::recursive);
}

}  // namespace lbdem::restart_test
