// Derived numbers and warnings that a module reports to `lbdem check`, `run` and run.json.
#pragma once
#include <string>
#include <vector>

namespace lbdem {

struct Derived {
  std::string name;  ///< e.g. "tau", "lattice Mach"
  double value;      ///< in `unit`
  std::string unit;  ///< "-", "m", "s", ...
  std::string note;  ///< optional: which criterion set it, etc.
};

struct Diagnostic {
  enum class Level { kInfo, kWarning, kRefuse };
  Level level;
  std::string key;      ///< the deck key to change
  std::string message;  ///< what is wrong and what to change
};

struct Report {
  std::vector<Derived> derived;
  std::vector<Diagnostic> diagnostics;
  void add(std::string name, double value, std::string unit, std::string note = {}) {
    derived.push_back({std::move(name), value, std::move(unit), std::move(note)});
  }
  void warn(std::string key, std::string msg) {
    diagnostics.push_back({Diagnostic::Level::kWarning, std::move(key), std::move(msg)});
  }
  void refuse(std::string key, std::string msg) {
    diagnostics.push_back({Diagnostic::Level::kRefuse, std::move(key), std::move(msg)});
  }
  bool refused() const {
    for (const auto& d : diagnostics)
      if (d.level == Diagnostic::Level::kRefuse) return true;
    return false;
  }
};

}  // namespace lbdem
