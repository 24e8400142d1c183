// Graceful stop on SIGTERM, SIGINT and SIGUSR1 (batch systems' warning before the time
// limit). The handler only records the signal; the run loop asks at each step boundary
// (stop_agreed: one reduction, so every rank stops at the same step), writes a final state
// snapshot and exits with status 3. A second SIGTERM/SIGINT while a stop is pending ends
// the process at once (the default action).
#pragma once
#include <mpi.h>

#include <stdexcept>
#include <string>

namespace wetpack {

/// Installs the stop handlers with sigaction, replacing PETSc's (call after PetscInitialize).
void install_stop_handlers();

/// The signal received since the handlers were installed (0: none). Async-signal-safe read.
int pending_stop_signal();

/// Forgets a pending signal (tests).
void clear_stop_signal();

/// "SIGTERM", "SIGINT", "SIGUSR1" or "signal N".
std::string signal_name(int signal);

/// Thrown by the run loop once all ranks agreed to stop and the final state is written.
struct StopRequested : std::runtime_error {
  StopRequested(int signal, std::string snapshot)
      : std::runtime_error("stopped by " + signal_name(signal)), signal(signal),
        snapshot(std::move(snapshot)) {}
  int signal;           ///< the signal agreed on (the largest number any rank received)
  std::string snapshot; ///< path of the final state snapshot
};

/// Exit status of a run stopped by a signal with its state saved.
inline constexpr int kExitStopped = 3;

} // namespace wetpack
