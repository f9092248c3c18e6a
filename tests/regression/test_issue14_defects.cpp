// The defects that fuzzing, kill -9 and a full disk found (issue 14), one
// test each, named after the defect's number in the issue. Each runs the
// real binary as a user would, or reads and writes real snapshot files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../support/messages.hpp"
#include "../support/process.hpp"
#include "sph/snapshot.hpp"

namespace fs = std::filesystem;

namespace {

using sph::testing_support::contains;
using sph::testing_support::ProcessOptions;
using sph::testing_support::ProcessResult;
using sph::testing_support::ScratchFolder;
using sph::testing_support::slurp;

const std::string kBinary = SPH_BINARY;

std::string tag() {
  const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = std::string("issue14_") + test->test_suite_name() + "_" + test->name();
  std::replace(name.begin(), name.end(), '/', '_');
  return name;
}

ProcessResult sph_run(const fs::path& scratch, std::vector<std::string> args,
                      const ProcessOptions& options = {}) {
  args.insert(args.begin(), kBinary);
  return sph::testing_support::run_process(args, scratch, options);
}

// A small Sod: 90 particles, outputs at 0.01, 0.02, 0.03, 0.04.
std::vector<std::string> small_sod(const fs::path& out) {
  return {"run",   "sod",           "--set",  "problem.resolution=80",
          "--set", "time.end=0.04", "--set",  "output.every=0.01",
          "--out", out.string(),    "--quiet"};
}

// Exit 2, one line on stderr that contains `key`, and no output folder.
void expect_refused(const ProcessResult& r, const std::string& key, const fs::path& out) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.signal, 0);
  EXPECT_TRUE(contains(r.err, key));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(out)) << "something was written in " << out;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// statistics.csv without its last column, wall_seconds, which differs per run.
std::vector<std::string> statistics_without_wall_time(const fs::path& file) {
  std::vector<std::string> rows;
  for (const auto& line : lines_of(slurp(file))) rows.push_back(line.substr(0, line.rfind(',')));
  return rows;
}

std::vector<std::string> temporaries_in(const fs::path& dir) {
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp-") != std::string::npos)
      found.push_back(e.path().filename().string());
  return found;
}

// ---------------------------------------------------------------- 1

TEST(Defect1FullDisk, RunFailsWithExitOneAndKeepsNothingHalfWritten) {
  ScratchFolder scratch(tag());
  const fs::path out = scratch.path() / "out";
  // Room for scene.toml and statistics.csv, not for a 90-particle snapshot
  // (about 31 KB).
  ProcessOptions options;
  options.file_size_limit = 20000;
  const ProcessResult r = sph_run(scratch.path(), small_sod(out), options);
  EXPECT_EQ(r.signal, 0) << "crashed: " << r.err;
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "snapshot_0000.h5"));
  EXPECT_TRUE(contains(r.err, std::strerror(EFBIG)));
  for (const auto& line : lines_of(r.err)) EXPECT_TRUE(contains(line, "snapshot")) << r.err;
  EXPECT_TRUE(temporaries_in(out).empty());
  EXPECT_FALSE(fs::exists(out / "snapshot_0000.h5"));
}

TEST(Defect12FullDisk, SceneFileErrorSaysWhyAndLeavesNoEmptyFile) {
  ScratchFolder scratch(tag());
  const fs::path out = scratch.path() / "out";
  ProcessOptions options;
  options.file_size_limit = 700;  // less than scene.toml, more than the message
  const ProcessResult r = sph_run(scratch.path(), small_sod(out), options);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "scene.toml"));
  EXPECT_TRUE(contains(r.err, std::strerror(EFBIG)));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(out / "scene.toml"));
  EXPECT_TRUE(temporaries_in(out).empty());
}

// ---------------------------------------------------------------- 2

TEST(Defect2Statistics, RestartInPlaceGivesEveryRowExactlyOnce) {
  ScratchFolder scratch(tag());
  const fs::path out = scratch.path() / "out";
  ASSERT_EQ(sph_run(scratch.path(), small_sod(out)).exit_code, 0);
  const auto whole = statistics_without_wall_time(out / "statistics.csv");
  ASSERT_GT(whole.size(), 6u);
  // What a kill -9 leaves: rows past the restart point and a half line.
  std::ofstream(out / "statistics.csv", std::ios::app) << "0.0399,41,0.0001,1.1";
  auto args = small_sod(out);
  args.insert(args.end(), {"--restart", (out / "snapshot_0002.h5").string(), "--overwrite"});
  const ProcessResult r = sph_run(scratch.path(), args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(statistics_without_wall_time(out / "statistics.csv"), whole);
}

// ---------------------------------------------------------------- 3

TEST(Defect3DeepNesting, FiftyThousandNestedTablesAreRefusedNotACrash) {
  ScratchFolder scratch(tag());
  const fs::path scene = scratch.path() / "deep.toml", out = scratch.path() / "out";
  std::string header = "[a";
  for (int i = 0; i < 50000; ++i) header += ".a";
  std::ofstream(scene) << "[problem]\ngenerator = \"sod\"\n" << header << "]\n";
  expect_refused(sph_run(scratch.path(), {"run", scene.string(), "--out", out.string()}),
                 "deep.toml:3: tables, keys and lists nest more than 16 levels", out);
  const std::string lists(50000, '[');
  expect_refused(sph_run(scratch.path(),
                         {"run", "sod", "--set", "output.times=" + lists, "--out", out.string()}),
                 "--set output.times", out);
}

// ---------------------------------------------------------------- 4 and 10

// A copy of `from` changed by `edit`, written as a real snapshot.
template <class Edit>
fs::path edited_snapshot(const fs::path& from, const fs::path& to, Edit edit) {
  auto snap = sph::read_snapshot<1>(from);
  edit(snap);
  sph::write_snapshot<1>(to, snap.particles, snap.domain, snap.info);
  return to;
}

class RestartFrom : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_EQ(sph_run(scratch_.path(), small_sod(run_)).exit_code, 0); }
  fs::path snapshot() const { return run_ / "snapshot_0002.h5"; }
  ProcessResult restart(const fs::path& snap, std::vector<std::string> sets = {}) {
    std::vector<std::string> args = small_sod(out_);
    for (const auto& s : sets) args.insert(args.end(), {"--set", s});
    args.insert(args.end(), {"--restart", snap.string()});
    return sph_run(scratch_.path(), args);
  }
  ScratchFolder scratch_{tag()};
  fs::path run_ = scratch_.path() / "run", out_ = scratch_.path() / "out";
};

TEST_F(RestartFrom, Defect4NanTimeIsRefusedByRestartAndCompare) {
  const fs::path bad = edited_snapshot(snapshot(), scratch_.path() / "nan_time.h5",
                                       [](auto& s) { s.info.time = std::nan(""); });
  const ProcessResult r = restart(bad);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "Header/Time is nan"));
  EXPECT_FALSE(fs::exists(out_));
  const ProcessResult c = sph_run(scratch_.path(), {"compare", bad.string()});
  EXPECT_EQ(c.exit_code, 1) << c.err;
  EXPECT_TRUE(contains(c.err, "Header/Time is nan"));
}

TEST_F(RestartFrom, Defect10NegativeTimeIsRefused) {
  const fs::path bad = edited_snapshot(snapshot(), scratch_.path() / "negative.h5",
                                       [](auto& s) { s.info.time = -0.5; });
  const ProcessResult r = restart(bad);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "Header/Time is -0.5"));
}

TEST_F(RestartFrom, Defect10AnotherKernelGammaResolutionOrBoxIsRefusedByName) {
  expect_refused(restart(snapshot(), {"kernel.name=quintic_spline"}), "kernel.name", out_);
  expect_refused(restart(snapshot(), {"eos.gamma=1.6"}), "eos.gamma", out_);
  expect_refused(restart(snapshot(), {"problem.resolution=160"}),
                 "the snapshot has 90 particles but the scene makes 180", out_);
  expect_refused(restart(snapshot(), {"problem.length=1.5"}), "box on axis 0", out_);
}

TEST_F(RestartFrom, Defect10CoordinatesOutsideTheBoxAreRefused) {
  const fs::path bad = edited_snapshot(snapshot(), scratch_.path() / "outside.h5",
                                       [](auto& s) { s.particles.position(0, 7) = 2.5; });
  expect_refused(restart(bad), "particle 7 has coordinate 0 = 2.5, outside the box [0, 2)", out_);
}

TEST_F(RestartFrom, Defect10DuplicateIdsAreRefused) {
  const fs::path bad = edited_snapshot(snapshot(), scratch_.path() / "twins.h5",
                                       [](auto& s) { s.particles.id[3] = s.particles.id[4]; });
  expect_refused(restart(bad), "particle ID 4 appears more than once", out_);
}

TEST_F(RestartFrom, Defect12CompareRefusesANanDensity) {
  const fs::path bad = edited_snapshot(snapshot(), scratch_.path() / "nan_density.h5",
                                       [](auto& s) { s.particles.density[5] = std::nan(""); });
  const ProcessResult c = sph_run(scratch_.path(), {"compare", bad.string()});
  EXPECT_EQ(c.exit_code, 1) << c.out << c.err;
  EXPECT_TRUE(contains(c.err, "PartType0/Densities of particle ID 5 is not finite"));
}

// ---------------------------------------------------------------- 5, 6, 7, 9, 11

struct BadSet {
  std::string assignment, key;
};

class Refused : public ::testing::TestWithParam<BadSet> {};

TEST_P(Refused, WithExitTwoNamingTheKeyAndNothingWritten) {
  ScratchFolder scratch(tag());
  const fs::path out = scratch.path() / "out";
  const ProcessResult r =
      sph_run(scratch.path(), {"run", "sod", "--set", GetParam().assignment, "--out", out.string()},
              ProcessOptions{20, -1});
  EXPECT_FALSE(r.timed_out);
  expect_refused(r, GetParam().key, out);
}

INSTANTIATE_TEST_SUITE_P(
    Defect5NotFinite, Refused,
    ::testing::Values(
        BadSet{"time.end=inf", "time.end"}, BadSet{"time.end=1e308", "time.end"},
        BadSet{"kernel.eta=inf", "kernel.eta"}, BadSet{"kernel.eta=1e308", "kernel.eta"},
        BadSet{"eos.gamma=1e308", "eos.gamma"},
        BadSet{"effects.artificial_viscosity.alpha=1e308", "effects.artificial_viscosity.alpha"},
        BadSet{"effects.artificial_viscosity.beta=inf", "effects.artificial_viscosity.beta"},
        BadSet{"effects.artificial_conductivity.alpha_u=1e308",
               "effects.artificial_conductivity.alpha_u"},
        BadSet{"time.dt_floor=1e308", "time.dt_floor"},
        BadSet{"problem.left=[1.0, 0.0, 1e308]", "problem.left"},
        BadSet{"problem.right=[0.125, inf, 0.1]", "problem.right"},
        BadSet{"output.every=inf", "output.every"}, BadSet{"output.every=nan", "output.every"}));

INSTANTIATE_TEST_SUITE_P(
    Defect6HugeIntegers, Refused,
    ::testing::Values(BadSet{"kernel.eta=9007199254740993", "kernel.eta"},
                      BadSet{"problem.seed=-9223372036854775808", "problem.seed"},
                      BadSet{"time.end=-9223372036854775808", "time.end"},
                      BadSet{"problem.dimension=9223372036854775807", "problem.dimension"}));

INSTANTIATE_TEST_SUITE_P(
    Defect7HugeResolution, Refused,
    ::testing::Values(BadSet{"problem.resolution=1e9", "limits.max_particles"},
                      BadSet{"problem.resolution=1e100", "limits.max_particles"},
                      BadSet{"limits.max_particles=100", "limits.max_particles"}));

INSTANTIATE_TEST_SUITE_P(Defect9TooManySnapshots, Refused,
                         ::testing::Values(BadSet{"output.every=1e-7", "limits.max_snapshots"},
                                           BadSet{"output.every=1e-300", "limits.max_snapshots"},
                                           BadSet{"limits.max_output_gb=1e-6",
                                                  "limits.max_output_gb"}));

INSTANTIATE_TEST_SUITE_P(Defect11Newline, Refused,
                         ::testing::Values(BadSet{"problem.description=first\nsecond",
                                                  "problem.description"},
                                           BadSet{"kernel.eta=1.2\nkernel.name=x", "kernel.eta"}));

TEST(Defect5NotFinite, AFiniteButUnreachableEndTimeIsRefusedBeforeRunning) {
  ScratchFolder scratch(tag());
  const fs::path out = scratch.path() / "out";
  const ProcessResult r = sph_run(
      scratch.path(),
      {"run", "sod", "--set", "time.end=1e50", "--set", "output.every=0", "--out", out.string()},
      ProcessOptions{20, -1});
  EXPECT_FALSE(r.timed_out);
  expect_refused(r, "time.end = 1e+50 needs about", out);
  EXPECT_TRUE(contains(r.err, "time.max_steps"));
}

TEST(Defect7HugeResolution, ThreeDimensionsGiveTheFiguresNotBadAlloc) {
  ScratchFolder scratch(tag());
  const fs::path out = scratch.path() / "out";
  const ProcessResult r =
      sph_run(scratch.path(),
              {"run", "sedov", "--set", "problem.resolution=100000", "--out", out.string()});
  expect_refused(r, "makes about 1e+15 particles in 3D", out);
  EXPECT_TRUE(contains(r.err, "GB of memory; this machine has"));
}

// ---------------------------------------------------------------- 8

TEST(Defect8StrayNames, RestartInPlaceAndOverwriteLeaveTheUsersFilesAlone) {
  ScratchFolder scratch(tag());
  const fs::path out = scratch.path() / "out";
  ASSERT_EQ(sph_run(scratch.path(), small_sod(out)).exit_code, 0);
  fs::copy_file(out / "snapshot_0002.h5", out / "snapshot_final.h5");
  fs::copy_file(out / "snapshot_0002.h5", out / "snapshot_mine.h5");
  std::ofstream(out / "snapshot_12.h5") << "not ours: three digits too few";
  auto args = small_sod(out);
  args.insert(args.end(), {"--restart", (out / "snapshot_0002.h5").string(), "--overwrite"});
  const ProcessResult r = sph_run(scratch.path(), args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  auto fresh = small_sod(out);
  fresh.push_back("--overwrite");
  EXPECT_EQ(sph_run(scratch.path(), fresh).exit_code, 0);
  for (const char* name : {"snapshot_final.h5", "snapshot_mine.h5", "snapshot_12.h5"})
    EXPECT_TRUE(fs::exists(out / name)) << name << " was deleted";
  EXPECT_TRUE(fs::exists(out / "snapshot_0004.h5"));
}

TEST(Defect8StrayNames, RestartFromAUserNamedSnapshotKeepsTheEarlierOutputs) {
  ScratchFolder scratch(tag());
  const fs::path out = scratch.path() / "out";
  ASSERT_EQ(sph_run(scratch.path(), small_sod(out)).exit_code, 0);
  const auto whole = statistics_without_wall_time(out / "statistics.csv");
  fs::copy_file(out / "snapshot_0002.h5", out / "snapshot_final.h5");
  auto args = small_sod(out);
  args.insert(args.end(), {"--restart", (out / "snapshot_final.h5").string(), "--overwrite"});
  ASSERT_EQ(sph_run(scratch.path(), args).exit_code, 0);
  for (const char* name : {"snapshot_0000.h5", "snapshot_0001.h5", "snapshot_0002.h5",
                           "snapshot_0004.h5", "snapshot_final.h5"})
    EXPECT_TRUE(fs::exists(out / name)) << name;
  EXPECT_EQ(statistics_without_wall_time(out / "statistics.csv"), whole);
}

// ---------------------------------------------------------------- 12

TEST(Defect12MissingGenerator, NamesProblemGeneratorAndItsChoices) {
  ScratchFolder scratch(tag());
  const fs::path scene = scratch.path() / "nogen.toml", out = scratch.path() / "out";
  std::ofstream(scene) << "[problem]\nresolution = 80\nleft = [1.0, 0.0, 1.0]\n";
  expect_refused(sph_run(scratch.path(), {"run", scene.string(), "--out", out.string()}),
                 "required key 'problem.generator' is missing", out);
}

}  // namespace
