// The stop flag of SIGINT/SIGTERM (core/stop.hpp).
#include "lbdem/core/stop.hpp"

#include <csignal>

namespace lbdem {

namespace {
volatile std::sig_atomic_t g_stop_signal = 0;
}  // namespace

int stop_signal() {
  return g_stop_signal;
}

void set_stop_signal(int signo) {
  g_stop_signal = signo;
}

std::string signal_name(int signo) {
  if (signo == SIGINT) return "SIGINT";
  if (signo == SIGTERM) return "SIGTERM";
  return "signal " + std::to_string(signo);
}

StopRequested::StopRequested(int signo, const std::string& during)
    : std::runtime_error("stopped by " + signal_name(signo) + " during " + during +
                         ", before the first step: no state to save"),
      signal_(signo) {}

}  // namespace lbdem
