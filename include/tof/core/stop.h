#pragma once
// A process-wide stop request (SIGINT / SIGTERM in the command line), for long steps that
// cannot take a cancel callback of their own: model import waits on it.
namespace tof {

// Async-signal-safe: may be called from a signal handler.
void request_stop(int signal);
// The signal that asked to stop, or 0.
int stop_requested();

}  // namespace tof
