// statistics.csv grows on disk while a run goes, row by row: a batch job's
// statistics could be read only at the end (or each 8 KB, ~30 rows, when the
// stream's buffer filled).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <thread>

#include "../support/process.hpp"

namespace {

using namespace sph::testing_support;

TEST(BatchLog, StatisticsRowsReachTheDiskAsTheRunGoes) {
  ScratchFolder scratch("batch_log");
  const auto out = scratch.path() / "run";
  const pid_t child = start_process(
      {SPH_BINARY, "run", "sedov", "--set", "problem.dimension=2", "--set", "problem.resolution=48",
       "--set", "output.every=0", "--quiet", "--threads", "1", "--out", out.string()},
      scratch.path());
  // Row counts seen on disk before the final snapshot exists.
  std::vector<long> seen;
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (::waitpid(child, &status, WNOHANG) == 0 && std::chrono::steady_clock::now() < deadline) {
    if (!std::filesystem::exists(out / "snapshot_0001.h5")) {
      const std::string csv = slurp(out / "statistics.csv");
      const long rows = std::count(csv.begin(), csv.end(), '\n') - 1;
      if (rows > 0 && (seen.empty() || seen.back() != rows)) seen.push_back(rows);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << slurp(scratch.path() / "stderr.txt");
  // Rows 2 to 20 appear one or a few at a time, not in one 8 KB block.
  const auto small =
      std::count_if(seen.begin(), seen.end(), [](long rows) { return rows >= 2 && rows <= 20; });
  EXPECT_GE(small, 5) << "row counts seen during the run: " << seen.size();
}

}  // namespace
