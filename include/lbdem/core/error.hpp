// Error types and process exit codes. One place for every failure a user can see.
#pragma once
#include <stdexcept>
#include <string>

namespace lbdem {

/// Exit codes of the lbdem binary (documented in docs/deck.md).
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,   ///< unexpected error (I/O, internal)
  kExitDeck = 2,      ///< deck or command line is invalid
  kExitRefused = 3,   ///< settings outside the stable/valid range: the run did not start
  kExitWatchdog = 4,  ///< the run went unstable and was stopped by the watchdog
  /// SIGINT/SIGTERM: the run stopped after the current step with a checkpoint written
  kExitInterrupted = 5,
};

/// A deck error: names the key and the line it came from ("--set" for overrides).
class DeckError : public std::runtime_error {
 public:
  DeckError(std::string key, std::string where, const std::string& message)
      : std::runtime_error(key + " (" + where + "): " + message),
        key_(std::move(key)),
        where_(std::move(where)) {}
  const std::string& key() const { return key_; }
  const std::string& where() const { return where_; }

 private:
  std::string key_, where_;
};

/// Settings known to be unstable or invalid; raised before the run starts.
class RefusedError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The watchdog found NaN/Inf or a runaway value during a run.
class WatchdogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace lbdem
