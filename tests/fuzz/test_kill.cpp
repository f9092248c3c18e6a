// kill -9 at random moments, then the documented same-folder restart
// (issue 14, defect 2): nothing may be lost. After every kill each snapshot
// in the folder reads and equals the uninterrupted run's bit for bit, and
// statistics.csv holds a prefix of its rows; after the last restart it holds
// exactly its rows (wall time aside) and every snapshot is there.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../support/process.hpp"
#include "sph/snapshot.hpp"

namespace fs = std::filesystem;

namespace {

using sph::testing_support::ProcessOptions;
using sph::testing_support::ScratchFolder;
using sph::testing_support::slurp;

// 900 particles, 20 snapshots, a few seconds on this project's machine.
std::vector<std::string> sod(const fs::path& out) {
  return {SPH_BINARY,
          "run",
          "sod",
          "--set",
          "output.every=0.01",
          "--set",
          "problem.resolution=800",
          "--out",
          out.string(),
          "--quiet",
          "--overwrite"};
}

// statistics.csv rows without wall_seconds; a last line without its newline
// (cut by the kill) is left out.
std::vector<std::string> rows(const fs::path& file) {
  std::vector<std::string> out;
  std::istringstream in(slurp(file));
  for (std::string line; std::getline(in, line);)
    if (!in.eof()) out.push_back(line.substr(0, line.rfind(',')));
  return out;
}

std::vector<int> snapshot_numbers(const fs::path& dir) {
  static const std::regex numbered(R"(snapshot_([0-9]{4})\.h5)");
  std::vector<int> numbers;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::smatch m;
    const std::string name = e.path().filename().string();
    if (std::regex_match(name, m, numbered)) numbers.push_back(std::stoi(m[1]));
  }
  std::sort(numbers.begin(), numbers.end());
  return numbers;
}

std::string name_of(int k) {
  char name[32];
  std::snprintf(name, sizeof name, "snapshot_%04d.h5", k);
  return name;
}

template <class A>
bool same_bits(const A& a, const A& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), sizeof(typename A::Scalar) * a.size()) == 0;
}

// The state in two snapshots is the same, bit for bit.
::testing::AssertionResult same_state(const fs::path& a, const fs::path& b) {
  const auto x = sph::read_snapshot<1>(a), y = sph::read_snapshot<1>(b);
  const auto& p = x.particles;
  const auto& q = y.particles;
  if (x.info.time != y.info.time || x.info.step != y.info.step)
    return ::testing::AssertionFailure() << a << " and " << b << " differ in time or step";
  if (!same_bits(p.position, q.position) || !same_bits(p.velocity, q.velocity) ||
      !same_bits(p.internal_energy, q.internal_energy) || !same_bits(p.density, q.density) ||
      !same_bits(p.smoothing_length, q.smoothing_length) || !same_bits(p.id, q.id))
    return ::testing::AssertionFailure() << a << " and " << b << " differ in their particles";
  return ::testing::AssertionSuccess();
}

TEST(KillNine, RestartsInPlaceLoseNoRowAndNoSnapshot) {
  ScratchFolder scratch("kill9");
  const fs::path reference = scratch.path() / "reference", out = scratch.path() / "killed";
  const auto started = std::chrono::steady_clock::now();
  ASSERT_EQ(sph::testing_support::run_process(sod(reference), scratch.path(), ProcessOptions{120})
                .exit_code,
            0);
  // Kills land anywhere in a run of this length, however busy the machine.
  const double run_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  const auto all_rows = rows(reference / "statistics.csv");
  const auto all_snapshots = snapshot_numbers(reference);
  ASSERT_EQ(all_snapshots.size(), 21u);

  std::mt19937 random(1415);
  int kills = 0;
  for (int trial = 0; trial < 12 && kills < 4; ++trial) {
    auto args = sod(out);
    const auto present = fs::exists(out) ? snapshot_numbers(out) : std::vector<int>{};
    // A kill after the final snapshot leaves nothing to continue (a restart
    // from time.end is refused); the checks after the loop still apply.
    if (!present.empty() && present.back() == all_snapshots.back()) break;
    if (!present.empty())
      args.insert(args.end(), {"--restart", (out / name_of(present.back())).string()});
    const pid_t child = sph::testing_support::start_process(args, scratch.path());
    std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(
        std::uniform_real_distribution<double>(0.1, 0.9)(random) * run_ms));
    int status = 0;
    ::kill(child, SIGKILL);
    ::waitpid(child, &status, 0);
    if (WIFEXITED(status)) {
      ASSERT_EQ(WEXITSTATUS(status), 0) << slurp(scratch.path() / "stderr.txt");
      break;  // finished before the kill
    }
    ++kills;
    std::printf("kill %d: %zu snapshots, %zu rows on disk\n", kills,
                fs::exists(out) ? snapshot_numbers(out).size() : 0u,
                fs::exists(out / "statistics.csv") ? rows(out / "statistics.csv").size() : 0u);
    if (!fs::exists(out / "statistics.csv")) continue;
    for (int k : snapshot_numbers(out))
      EXPECT_TRUE(same_state(out / name_of(k), reference / name_of(k)));
    const auto got = rows(out / "statistics.csv");
    ASSERT_LE(got.size(), all_rows.size());
    EXPECT_TRUE(std::equal(got.begin(), got.end(), all_rows.begin()))
        << "after kill " << kills << " statistics.csv is not a prefix of the uninterrupted run's";
  }
  EXPECT_GE(kills, 2) << "the runs ended before they could be killed";
  // The last restart, to the end (unless a run finished).
  const auto present = snapshot_numbers(out);
  if (present.empty() || present.back() != all_snapshots.back()) {
    auto args = sod(out);
    if (!present.empty())
      args.insert(args.end(), {"--restart", (out / name_of(present.back())).string()});
    const auto last = sph::testing_support::run_process(args, scratch.path(), ProcessOptions{120});
    ASSERT_EQ(last.exit_code, 0) << last.err;
  }
  EXPECT_EQ(snapshot_numbers(out), all_snapshots);
  for (int k : all_snapshots) EXPECT_TRUE(same_state(out / name_of(k), reference / name_of(k)));
  EXPECT_EQ(rows(out / "statistics.csv"), all_rows);
}

}  // namespace
