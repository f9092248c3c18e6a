// The tools a new user meets first, run as they would run them: tools/run
// (folders named after the scene and its overrides, never replaced without
// --overwrite), cmake --install (the installed sph finds its scenes), and
// the citation file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "../support/messages.hpp"
#include "../support/python.hpp"
#include "../support/scene_runner.hpp"

namespace fs = std::filesystem;

namespace {

using sph::testing_support::contains;
using sph::testing_support::run_command;
using sph::testing_support::shell_quote;

const fs::path kTools = SPH_PYTHON_TOOLS;
const fs::path kSource = kTools.parent_path();
const fs::path kBuild = fs::path(SPH_BINARY).parent_path().parent_path();

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

// A fresh, existing folder under the temp dir, removed on scope exit.
struct Folder : sph::testing_support::TempFolder {
  explicit Folder(const std::string& tag) : TempFolder("tools_" + tag) {
    fs::create_directories(path());
  }
};

TEST(ToolsRun, NamesTheFolderAfterTheSceneAndRefusesToReplaceIt) {
  Folder root("run");
  // SPH_SKIP_BUILD: a build here would relink sph under the tests running beside this one.
  const std::string run = "SPH_SKIP_BUILD=1 SPH_OUTPUT_ROOT=" + shell_quote(root.path().string()) +
                          " " + shell_quote((kTools / "run").string()) +
                          " sod --set problem.resolution=80 --set time.end=0.01";
  const auto first = run_command(run);
  ASSERT_EQ(first.status, 0) << first.output;
  const fs::path out = root.path() / "sod+problem.resolution=80+time.end=0.01";
  ASSERT_TRUE(fs::is_regular_file(out / "summary.json")) << first.output;
  const std::string summary = read_file(out / "summary.json");

  const auto again = run_command(run);
  EXPECT_EQ(again.status, 2) << again.output;
  EXPECT_TRUE(contains(again.output, out.string() + " already holds a run"));
  EXPECT_TRUE(contains(again.output,
                       "sod --set problem.resolution=80 --set time.end=0.01 "
                       "--overwrite"));
  EXPECT_EQ(read_file(out / "summary.json"), summary);  // nothing lost

  // Another override is another folder; the first run stays.
  const auto other = run_command(run + " --set kernel.name=quintic_spline");
  ASSERT_EQ(other.status, 0) << other.output;
  EXPECT_TRUE(fs::is_regular_file(
      root.path() / "sod+problem.resolution=80+time.end=0.01+kernel.name=quintic_spline" /
      "summary.json"));
  EXPECT_EQ(read_file(out / "summary.json"), summary);

  const auto replaced = run_command(run + " --overwrite");
  EXPECT_EQ(replaced.status, 0) << replaced.output;
}

TEST(Install, InstalledBinaryFindsItsScenesAndTheToolsFindIt) {
  Folder prefix("install");
  const auto install = run_command("cmake --install " + shell_quote(kBuild.string()) +
                                   " --prefix " + shell_quote(prefix.path().string()));
  ASSERT_EQ(install.status, 0) << install.output;
  const fs::path sph = prefix.path() / "bin" / "sph";
  for (const fs::path& file :
       {sph, prefix.path() / "share/sph/problems/sod.toml",
        prefix.path() / "share/sph/problems/sound_wave.toml",
        prefix.path() / "share/sph/tools/plot", prefix.path() / "share/sph/tools/sph_maps.py",
        prefix.path() / "share/doc/sph/LICENSE", prefix.path() / "share/doc/sph/CITATION.cff"})
    EXPECT_TRUE(fs::is_regular_file(file)) << file;
  // From a folder with no problems/ of its own.
  Folder elsewhere("install_cwd");
  const std::string cd = "cd " + shell_quote(elsewhere.path().string()) + " && ";
  const auto list = run_command(cd + shell_quote(sph.string()) + " list");
  ASSERT_EQ(list.status, 0) << list.output;
  EXPECT_TRUE(
      contains(list.output, "Scenes in " + (prefix.path() / "share/sph/problems").string() + ":"));
  const auto dry = run_command(cd + shell_quote(sph.string()) + " run sound_wave --dry-run");
  ASSERT_EQ(dry.status, 0) << dry.output;
  EXPECT_TRUE(contains(dry.output, (prefix.path() / "share/sph/problems").string()));
  const auto help =
      run_command(shell_quote((prefix.path() / "share/sph/tools/plot").string()) + " --help");
  if (help.status == 1 && contains(help.output, "no Python 3 interpreter"))
    GTEST_SKIP() << help.output;
  ASSERT_EQ(help.status, 0) << help.output;
  EXPECT_TRUE(contains(help.output, sph.string())) << help.output;
}

TEST(Citation, VersionAndLicenceMatchTheProject) {
  const std::string cff = read_file(kSource / "CITATION.cff");
  EXPECT_TRUE(contains(cff, std::string("\nversion: ") + SPH_VERSION + "\n"));
  EXPECT_TRUE(contains(cff, "license: BSD-3-Clause"));
  EXPECT_TRUE(contains(read_file(kSource / "LICENSE"), "BSD 3-Clause License"));
}

}  // namespace
