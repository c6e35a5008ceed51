// run_guarded: fork, limits in the child, the result through a pipe, the timeout in the parent.
#include "siftservo/sim/process_guard.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <new>

namespace siftservo::sim {

namespace {

using Clock = std::chrono::steady_clock;

// Exit statuses of the child besides 0 (nothing assimp or the C++ runtime would use).
constexpr int kExitOutOfMemory = 113;
constexpr int kExitFailed = 114;

/// The process's mapped address space now [bytes] (first field of /proc/self/statm, in pages).
std::size_t mapped_bytes() {
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return 0;
  unsigned long long pages = 0;
  const int read = std::fscanf(f, "%llu", &pages);
  std::fclose(f);
  if (read != 1) return 0;
  return static_cast<std::size_t>(pages) * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
}

bool write_all(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

void on_allocation_failure() { ::_exit(kExitOutOfMemory); }

/// The child: limits, then the work, the result into the pipe, _exit. Never returns.
[[noreturn]] void child_main(const std::function<std::string()>& work, int fd, pid_t parent, rlim_t address_space,
                             rlim_t cpu_seconds) {
  // Die with the parent (and do not start when it is already gone).
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (::getppid() != parent) ::_exit(kExitFailed);
  // Default dispositions and no blocked signals: a crash ends the child with its signal.
  for (const int s : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGTRAP, SIGSYS, SIGXCPU, SIGXFSZ, SIGPIPE, SIGINT,
                      SIGTERM, SIGHUP, SIGQUIT, SIGCHLD})
    std::signal(s, SIG_DFL);
  sigset_t none;
  sigemptyset(&none);
  ::sigprocmask(SIG_SETMASK, &none, nullptr);
  // Standard streams to /dev/null; no other descriptor of the parent stays open (a sibling's
  // pipe kept open here would delay its end of file). The pipe first moves above them (a parent
  // without a standard input got it as descriptor 0).
  if (fd < 3) {
    const int moved = ::fcntl(fd, F_DUPFD, 3);
    if (moved < 0) ::_exit(kExitFailed);
    fd = moved;
  }
  const int null = ::open("/dev/null", O_RDWR);
  if (null >= 0) {
    for (int std_fd = 0; std_fd < 3; ++std_fd)
      if (null != std_fd) ::dup2(null, std_fd);
    if (null > 2 && null != fd) ::close(null);
  }
  if (fd > 3) ::close_range(3, static_cast<unsigned>(fd - 1), 0);
  ::close_range(static_cast<unsigned>(fd + 1), ~0U, 0);
  // No core files, no file writes at all, the memory and CPU budgets.
  const rlimit zero{0, 0};
  ::setrlimit(RLIMIT_CORE, &zero);
  ::setrlimit(RLIMIT_FSIZE, &zero);
  const rlimit as{address_space, address_space};
  if (address_space > 0) ::setrlimit(RLIMIT_AS, &as);
  const rlimit cpu{cpu_seconds, cpu_seconds + 1};
  ::setrlimit(RLIMIT_CPU, &cpu);
  std::set_new_handler(on_allocation_failure);
  try {
    const std::string result = work();
    const std::uint64_t size = result.size();
    if (!write_all(fd, reinterpret_cast<const char*>(&size), sizeof size) ||
        !write_all(fd, result.data(), result.size()))
      ::_exit(kExitFailed);
    ::_exit(0);
  } catch (const std::bad_alloc&) {
    ::_exit(kExitOutOfMemory);
  } catch (...) {
    ::_exit(kExitFailed);
  }
}

/// Kills and reaps the child unless it was reaped already.
class Child {
 public:
  explicit Child(pid_t pid) : pid_(pid) {}
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (pid_ > 0) {
      kill();
      (void)wait_blocking();
    }
  }
  void kill() {
    if (pid_ > 0) ::kill(pid_, SIGKILL);
    killed_ = true;
  }
  [[nodiscard]] bool killed() const { return killed_; }
  /// The wait status, after a blocking wait.
  int wait_blocking() {
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    return status;
  }
  /// The wait status once the child ended before `deadline`; killed (and reaped) otherwise.
  int wait_until(Clock::time_point deadline) {
    int status = 0;
    for (;;) {
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_ || (r < 0 && errno != EINTR)) break;
      if (Clock::now() >= deadline) {
        kill();
        return wait_blocking();
      }
      ::usleep(200);
    }
    pid_ = -1;
    return status;
  }

 private:
  pid_t pid_;
  bool killed_ = false;
};

}  // namespace

std::string signal_name(int signal) {
  if (const char* abbrev = ::sigabbrev_np(signal)) return std::string("SIG") + abbrev;
  return "signal " + std::to_string(signal);
}

GuardResult run_guarded(const std::function<std::string()>& work, const GuardLimits& limits) {
  GuardResult result;
  const double timeout = std::clamp(limits.timeout_s, 0.001, 1e6);
  const std::size_t mapped = mapped_bytes();
  const rlim_t address_space =
      mapped == 0 ? 0 : static_cast<rlim_t>(mapped) + static_cast<rlim_t>(limits.memory_mib) * (1ULL << 20);
  const auto cpu_seconds = static_cast<rlim_t>(std::ceil(timeout)) + 1;
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    result.detail = std::string("cannot make a pipe: ") + std::strerror(errno);
    return result;
  }
  const pid_t parent = ::getpid();
  const auto start = Clock::now();
  const auto deadline = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout));
  const pid_t pid = ::fork();
  if (pid < 0) {
    result.detail = std::string("cannot start a process: ") + std::strerror(errno);
    ::close(fds[0]);
    ::close(fds[1]);
    return result;
  }
  if (pid == 0) {
    ::close(fds[0]);
    child_main(work, fds[1], parent, address_space, cpu_seconds);
  }
  ::close(fds[1]);
  Child child(pid);
  const int fd = fds[0];

  // The result: its length (8 bytes), then that many bytes; the child is killed at the deadline.
  std::uint64_t length = 0;
  std::size_t header_read = 0;
  bool complete = false;
  bool too_long = false;
  bool timed_out = false;
  char buffer[1 << 16];
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 1000)));
    if (ready < 0 && errno != EINTR) break;
    if (ready <= 0) continue;
    std::size_t want = sizeof buffer;
    if (header_read < sizeof length)
      want = sizeof length - header_read;
    else
      want = static_cast<std::size_t>(std::min<std::uint64_t>(want, length - result.bytes.size()));
    if (want == 0) {
      complete = true;
      break;
    }
    const ssize_t n =
        ::read(fd, header_read < sizeof length ? reinterpret_cast<char*>(&length) + header_read : buffer, want);
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      break;
    }
    if (n == 0) break;  // end of file: the child is gone (or closed the pipe)
    if (header_read < sizeof length) {
      header_read += static_cast<std::size_t>(n);
      if (header_read == sizeof length) {
        if (length > limits.max_result_bytes) {
          too_long = true;
          break;
        }
        // Grown as the bytes arrive (a claimed length is no reason to allocate it all at once).
        result.bytes.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(length, std::uint64_t{16} << 20)));
        if (length == 0) {
          complete = true;
          break;
        }
      }
      continue;
    }
    result.bytes.append(buffer, static_cast<std::size_t>(n));
    if (result.bytes.size() == length) {
      complete = true;
      break;
    }
  }
  ::close(fd);
  if (timed_out || too_long) child.kill();
  // A child that sent all of its result gets a moment past the deadline to exit.
  const int status = child.wait_until(complete ? std::max(deadline, Clock::now() + std::chrono::seconds(1)) : deadline);
  const bool killed_by_us = child.killed();

  if (too_long) {
    result.detail = "its result of " + std::to_string(length) + " bytes is over the limit of " +
                    std::to_string(limits.max_result_bytes) + " bytes";
  } else if (WIFSIGNALED(status)) {
    const int s = WTERMSIG(status);
    if (s == SIGXCPU || (s == SIGKILL && killed_by_us)) {
      result.outcome = GuardOutcome::kTimedOut;
    } else {
      result.outcome = GuardOutcome::kSignalled;
      result.signal = s;
      result.detail = signal_name(s);
    }
  } else if (WIFEXITED(status)) {
    const int code = WEXITSTATUS(status);
    if (code == kExitOutOfMemory) {
      result.outcome = GuardOutcome::kOutOfMemory;
    } else if (code != 0) {
      result.detail = "it exited with status " + std::to_string(code);
    } else if (!complete) {
      result.detail = "its result was cut short (" + std::to_string(result.bytes.size()) + " of " +
                      std::to_string(length) + " bytes)";
    } else {
      result.outcome = GuardOutcome::kFinished;
      return result;
    }
  } else {
    result.detail = "it ended with wait status " + std::to_string(status);
  }
  result.bytes.clear();
  return result;
}

}  // namespace siftservo::sim
