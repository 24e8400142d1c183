// Stop-signal handlers: record the signal in a sig_atomic_t and return (async-signal-safe);
// the run loop polls pending_stop_signal() at step boundaries.
#include "wetpack/core/stop_signal.hpp"

#include <csignal>

namespace wetpack {
namespace {

volatile std::sig_atomic_t g_stop_signal = 0; // the one process-wide flag a handler may set

extern "C" void on_stop_signal(int sig) {
  if (g_stop_signal != 0 && sig != SIGUSR1) {
    // Asked twice: give up the graceful stop and take the default action now.
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_stop_signal = sig;
}

} // namespace

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART; // system calls (file writes, MPI progress) resume
  for (int sig : {SIGTERM, SIGINT, SIGUSR1})
    sigaction(sig, &sa, nullptr);
}

int pending_stop_signal() {
  return static_cast<int>(g_stop_signal);
}

void clear_stop_signal() {
  g_stop_signal = 0;
}

std::string signal_name(int signal) {
  switch (signal) {
  case SIGTERM:
    return "SIGTERM";
  case SIGINT:
    return "SIGINT";
  case SIGUSR1:
    return "SIGUSR1";
  default:
    return "signal " + std::to_string(signal);
  }
}

} // namespace wetpack
