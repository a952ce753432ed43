// The stop request of SIGINT/SIGTERM, readable from every module: the handler (installed by
// the run, scene::detail::StopSignals) only sets a flag; the time loop reads it between steps
// and the long loops of set-up (the flow's development, the particles' filling) read it too.
#pragma once
#include <stdexcept>
#include <string>

namespace lbdem {

/// The signal that asked to stop (SIGINT, SIGTERM), or 0.
int stop_signal();
/// Set the flag (the signal handler; 0 clears it).
void set_stop_signal(int signo);

/// Thrown by a set-up loop when a stop was asked before the first step: there is no state to
/// save yet; the run ends with exit code 5 and run.json status "interrupted".
class StopRequested : public std::runtime_error {
 public:
  StopRequested(int signo, const std::string& during);
  int signal() const { return signal_; }

 private:
  int signal_;
};

/// Throw StopRequested when a stop was asked; `during` says what was under way.
inline void stop_point(const char* during) {
  if (const int s = stop_signal(); s != 0) throw StopRequested(s, during);
}

/// "SIGINT", "SIGTERM" or "signal N".
std::string signal_name(int signo);

}  // namespace lbdem
