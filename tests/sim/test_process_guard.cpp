// The process guard: work in a forked child under a timeout, a memory limit and no file writes;
// crashes, hangs and exhausted budgets come back as outcomes, the result as bytes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "siftservo/sim/process_guard.hpp"

namespace siftservo::sim {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

TEST(ProcessGuard, TheResultComesBackByteForByte) {
  std::string big(3 << 20, '\0');  // more than a pipe holds at once
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>(i * 131 % 251);
  const GuardResult r = run_guarded([&] { return big; }, GuardLimits{});
  ASSERT_EQ(r.outcome, GuardOutcome::kFinished) << r.detail;
  EXPECT_EQ(r.bytes, big);
  const GuardResult empty = run_guarded([] { return std::string(); }, GuardLimits{});
  EXPECT_EQ(empty.outcome, GuardOutcome::kFinished);
  EXPECT_TRUE(empty.bytes.empty());
}

TEST(ProcessGuard, ACrashIsASignalNotTheEndOfThisProcess) {
  const GuardResult segv = run_guarded(
      []() -> std::string {
        std::raise(SIGSEGV);
        return "not reached";
      },
      GuardLimits{});
  EXPECT_EQ(segv.outcome, GuardOutcome::kSignalled);
  EXPECT_EQ(segv.signal, SIGSEGV);
  EXPECT_EQ(segv.detail, "SIGSEGV");
  const GuardResult abort = run_guarded([]() -> std::string { std::abort(); }, GuardLimits{});
  EXPECT_EQ(abort.outcome, GuardOutcome::kSignalled);
  EXPECT_EQ(abort.signal, SIGABRT);
  EXPECT_EQ(signal_name(SIGABRT), "SIGABRT");
}

TEST(ProcessGuard, AHangIsKilledAtTheTimeout) {
  GuardLimits limits;
  limits.timeout_s = 0.3;
  const auto start = Clock::now();
  const GuardResult r = run_guarded(
      []() -> std::string {
        std::atomic<unsigned long> n{0};
        for (;;) n.fetch_add(1, std::memory_order_relaxed);
      },
      limits);
  const double took = seconds_since(start);
  EXPECT_EQ(r.outcome, GuardOutcome::kTimedOut);
  EXPECT_GE(took, 0.3);
  EXPECT_LT(took, 2.0);
  // Asleep (no CPU time) is the same.
  const GuardResult sleeping = run_guarded(
      []() -> std::string {
        ::sleep(30);
        return {};
      },
      limits);
  EXPECT_EQ(sleeping.outcome, GuardOutcome::kTimedOut);
}

TEST(ProcessGuard, AllocationsBeyondTheMemoryLimitAreOutOfMemory) {
  GuardLimits limits;
  limits.memory_mib = 64;
  const GuardResult r = run_guarded(
      []() -> std::string {
        std::vector<std::string> blocks;
        for (;;) blocks.emplace_back(std::size_t{1} << 20, 'x');
      },
      limits);
  EXPECT_EQ(r.outcome, GuardOutcome::kOutOfMemory) << r.detail;
  // Within the limit the same work finishes.
  const GuardResult small = run_guarded(
      [] {
        std::vector<std::string> blocks;
        for (int i = 0; i < 32; ++i) blocks.emplace_back(std::size_t{1} << 20, 'x');
        return std::to_string(blocks.size());
      },
      limits);
  EXPECT_EQ(small.outcome, GuardOutcome::kFinished) << small.detail;
  EXPECT_EQ(small.bytes, "32");
}

TEST(ProcessGuard, TheChildWritesNoFilesAndAResultOverTheLimitIsRefused) {
  const auto file = std::filesystem::path(SIFTSERVO_BINARY_DIR) / "test_output" / "guard_write.txt";
  std::filesystem::create_directories(file.parent_path());
  std::filesystem::remove(file);
  const GuardResult r = run_guarded(
      [&] {
        std::FILE* f = std::fopen(file.c_str(), "w");
        if (f == nullptr) return std::string("not opened");
        const bool wrote = std::fputs("written", f) >= 0 && std::fflush(f) == 0;
        std::fclose(f);
        return std::string(wrote ? "written" : "refused");
      },
      GuardLimits{});
  // Killed by SIGXFSZ on the write, or the write refused: either way nothing is in the file.
  if (r.outcome == GuardOutcome::kFinished) {
    EXPECT_NE(r.bytes, "written");
  } else {
    EXPECT_EQ(r.signal, SIGXFSZ) << r.detail;
  }
  EXPECT_EQ(std::filesystem::exists(file) ? std::filesystem::file_size(file) : 0U, 0U);

  GuardLimits limits;
  limits.max_result_bytes = 1000;
  const GuardResult long_result = run_guarded([] { return std::string(5000, 'x'); }, limits);
  EXPECT_EQ(long_result.outcome, GuardOutcome::kFailed);
  EXPECT_NE(long_result.detail.find("over the limit"), std::string::npos) << long_result.detail;
  const GuardResult exited = run_guarded([]() -> std::string { ::_exit(5); }, GuardLimits{});
  EXPECT_EQ(exited.outcome, GuardOutcome::kFailed);
  EXPECT_EQ(exited.detail, "it exited with status 5");
}

}  // namespace
}  // namespace siftservo::sim
