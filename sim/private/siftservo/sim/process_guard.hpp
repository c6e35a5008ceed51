// Runs a piece of work on untrusted input in a forked child process, under limits: an address
// space budget, CPU time and a wall-clock timeout the parent enforces. The child hands its result
// back through a pipe as bytes; a crash, a hang or an exhausted budget of the child is reported
// to the parent as an outcome instead of taking the process down. Private to sim.
#pragma once

#include <cstddef>
#include <functional>
#include <string>

namespace siftservo::sim {

struct GuardLimits {
  double timeout_s = 20.0;                    ///< wall clock from the fork (the CPU limit is a little above it)
  std::size_t memory_mib = 2048;              ///< address space the child may add to what it had at the fork
  std::size_t max_result_bytes = 1ULL << 30;  ///< a longer result is refused (the child is killed)
};

enum class GuardOutcome {
  kFinished,     ///< the child sent its result and exited with status 0: `bytes` holds it
  kSignalled,    ///< the child died of `signal` (a crash: SIGSEGV, SIGABRT, ...)
  kTimedOut,     ///< it ran past the timeout (killed) or past its CPU limit (SIGXCPU)
  kOutOfMemory,  ///< an allocation failed within its memory limit
  kFailed        ///< anything else: `detail` says what (exit status, a malformed or too long result)
};

struct GuardResult {
  GuardOutcome outcome = GuardOutcome::kFailed;
  std::string bytes;   ///< the result (Finished)
  int signal = 0;      ///< Signalled: the signal number
  std::string detail;  ///< Failed: what happened; Signalled: the signal's name ("SIGSEGV")
};

/// Runs `work` in a child process and returns its result. In the child only `work` runs (then
/// _exit: no destructors, no atexit handlers, no stdio flush of buffers inherited from this
/// process); its standard output and error go to /dev/null, every inherited file descriptor
/// but its end of the pipe is closed, core dumps are off, and it dies with this process. `work`
/// must not touch what other threads of this process own (OpenGL, OpenCV's thread pool, ...):
/// they do not exist in the child. A std::bad_alloc escaping `work` or an allocation failing
/// in it counts as OutOfMemory.
[[nodiscard]] GuardResult run_guarded(const std::function<std::string()>& work, const GuardLimits& limits);

/// "SIGSEGV" for SIGSEGV, "signal 42" for numbers without a name.
[[nodiscard]] std::string signal_name(int signal);

}  // namespace siftservo::sim
