// The `sph` command line, run as a user would: the real binary (SPH_BINARY),
// a fresh temporary folder per test, stdout, stderr and the exit status.
// Runs are tiny (resolution 80, t = 0.01: 90 particles, a few steps).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "../support/messages.hpp"
#include "../support/python.hpp"
#include "sph/json.hpp"
#include "sph/kernel.hpp"
#include "sph/registry.hpp"
#include "sph/snapshot.hpp"

namespace fs = std::filesystem;

namespace {

// "artificial_viscosity, artificial_conductivity, ...": how an error lists the
// effects, from the registry.
const std::string kEffectNames = [] {
  std::string text;
  for (const auto& name : sph::names_of(sph::effect_entries()))
    text += (text.empty() ? "" : ", ") + name;
  return text;
}();

using sph::testing_support::contains;

const std::string kBinary = SPH_BINARY;
const std::string kTinyRun = "--set time.end=0.01 --set problem.resolution=80";

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// Built by appending: GCC 12 gives a false -Wrestrict for "'" + s + "'".
std::string quote(const fs::path& path) {
  std::string quoted(1, '\'');
  quoted += path.string();
  quoted += '\'';
  return quoted;
}

// A folder per test (and per process, so that ctest -j can run them side by side).
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    path_ = fs::temp_directory_path() / ("sph_test_cli_" + std::to_string(::getpid()) + "_" + tag);
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string current_test_tag() {
  const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::string(test->test_suite_name()) + "_" + test->name();
}

struct Result {
  int status = -1;
  std::string out, err;
};

// Runs `sph ARGS` with its output captured in `scratch`.
Result sph(const std::string& args, const fs::path& scratch) {
  const fs::path out = scratch / "stdout.txt", err = scratch / "stderr.txt";
  const std::string command =
      quote(kBinary) + " " + args + " >" + quote(out) + " 2>" + quote(err) + " </dev/null";
  const int raw = std::system(command.c_str());
  Result r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = read_file(out);
  r.err = read_file(err);
  fs::remove(out);
  fs::remove(err);
  return r;
}

// Every file under `dir` with its bytes.
std::map<std::string, std::string> folder_contents(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    if (entry.is_regular_file())
      files[fs::relative(entry.path(), dir).string()] = read_file(entry.path());
  return files;
}

// A strict JSON syntax check (RFC 8259), enough to know a tool can parse it.
class JsonChecker {
 public:
  explicit JsonChecker(const std::string& text) : s_(text) {}
  bool valid() {
    skip_space();
    if (!value()) return false;
    skip_space();
    return i_ == s_.size();
  }

 private:
  bool value() {
    skip_space();
    if (i_ >= s_.size()) return false;
    const char c = s_[i_];
    if (c == '{') return sequence('}', true);
    if (c == '[') return sequence(']', false);
    if (c == '"') return string();
    if (literal("true") || literal("false") || literal("null")) return true;
    return number();
  }
  bool sequence(char close, bool object) {
    ++i_;
    skip_space();
    if (peek(close)) return ++i_, true;
    while (true) {
      skip_space();
      if (object) {
        if (!string()) return false;
        skip_space();
        if (!peek(':')) return false;
        ++i_;
      }
      if (!value()) return false;
      skip_space();
      if (peek(close)) return ++i_, true;
      if (!peek(',')) return false;
      ++i_;
    }
  }
  bool string() {
    if (!peek('"')) return false;
    for (++i_; i_ < s_.size(); ++i_) {
      const char c = s_[i_];
      if (c == '"') return ++i_, true;
      if (static_cast<unsigned char>(c) < 0x20) return false;
      if (c == '\\') {
        if (++i_ >= s_.size()) return false;
        if (s_[i_] == 'u') {
          for (int k = 0; k < 4; ++k)
            if (++i_ >= s_.size() || !std::isxdigit(static_cast<unsigned char>(s_[i_])))
              return false;
        } else if (std::string("\"\\/bfnrt").find(s_[i_]) == std::string::npos) {
          return false;
        }
      }
    }
    return false;
  }
  bool number() {
    static const std::regex pattern(R"(-?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?)");
    std::smatch m;
    const std::string rest = s_.substr(i_, 64);
    if (!std::regex_search(rest, m, pattern, std::regex_constants::match_continuous)) return false;
    i_ += static_cast<std::size_t>(m.length(0));
    return m.length(0) > 0;
  }
  bool literal(const char* word) {
    const std::string w(word);
    if (s_.compare(i_, w.size(), w) != 0) return false;
    i_ += w.size();
    return true;
  }
  bool peek(char c) const { return i_ < s_.size() && s_[i_] == c; }
  void skip_space() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  const std::string& s_;
  std::size_t i_ = 0;
};

bool is_json(const std::string& text) {
  return JsonChecker(text).valid();
}

TEST(Json, CheckerAcceptsJsonAndRejectsTheRest) {
  EXPECT_TRUE(is_json(R"({"a": [1, -2.5e-3, true, null, "x\"y"], "b": {}})"));
  EXPECT_FALSE(is_json(R"({"a": 1,})"));
  EXPECT_FALSE(is_json(R"({"a": nan})"));
  EXPECT_FALSE(is_json(R"([1, 2)"));
  EXPECT_FALSE(is_json(R"({'a': 1})"));
}

class Cli : public ::testing::Test {
 protected:
  TempDir temp{current_test_tag()};
  const fs::path& dir() const { return temp.path(); }
  Result run(const std::string& args) { return sph(args, dir()); }
};

TEST_F(Cli, HelpAndVersionExitZero) {
  const Result help = run("--help");
  EXPECT_EQ(help.status, 0) << help.err;
  EXPECT_TRUE(contains(help.out, "run"));
  EXPECT_TRUE(contains(help.out, "compare"));
  const Result version = run("--version");
  EXPECT_EQ(version.status, 0) << version.err;
  EXPECT_TRUE(contains(version.out, std::string("sph ") + SPH_VERSION));
  EXPECT_EQ(run("run --help").status, 0);
}

TEST_F(Cli, BadArgumentsExitTwo) {
  EXPECT_EQ(run("").status, 2);  // a subcommand is required
  EXPECT_EQ(run("frobnicate").status, 2);
  EXPECT_EQ(run("run sod --no-such-flag").status, 2);
  EXPECT_EQ(run("kernels --format xml").status, 2);
}

TEST_F(Cli, KernelsPrintsEveryKernelAndDimension) {
  const Result r = run("kernels");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto names = sph::names_of(sph::kernel_entries());
  int rows = 0;
  std::istringstream lines(r.out);
  for (std::string line; std::getline(lines, line);) {
    for (const auto& name : names) {
      const std::regex row("^" + name +
                           R"(\s+([123])\s+[0-9.]+\s+[0-9.]+\s+[0-9.]+\s+[0-9.]+\s+[0-9.]+\s*$)");
      if (std::regex_match(line, row)) ++rows;
    }
  }
  EXPECT_EQ(names.size(), 6u);
  EXPECT_EQ(rows, 18) << r.out;
  // Without --eta each row shows the kernel's default for its dimension.
  EXPECT_TRUE(
      std::regex_search(r.out, std::regex(R"(\ncubic_spline\s+3\s+2\s+\S+\s+\S+\s+1\.28\s)")))
      << r.out;
  EXPECT_TRUE(contains(run("kernels --eta 1.5").out, "neighbours for eta = 1.5"));
}

TEST_F(Cli, KernelsAsJsonIsValidJsonWithEighteenEntries) {
  const Result r = run("kernels --format json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(is_json(r.out)) << r.out;
  const std::regex object(R"(\{[^{}]*\})");
  int objects = 0;
  for (auto it = std::sregex_iterator(r.out.begin(), r.out.end(), object);
       it != std::sregex_iterator(); ++it) {
    const std::string o = it->str();
    for (const char* key : {"\"name\":", "\"dimension\":", "\"support\":", "\"normalisation\":"})
      EXPECT_TRUE(contains(o, key));
    ++objects;
  }
  EXPECT_EQ(objects, 18);
  EXPECT_TRUE(contains(r.out, R"({"name": "wendland_c6", "dimension": 3,)"));
  EXPECT_TRUE(contains(r.out, R"("default_eta": 1.28, "eta": 1.28)"));  // cubic spline, 3D
}

TEST_F(Cli, ListShowsSod) {
  const Result r = run("list");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(\n\s+sod\s+Sod shock tube)"))) << r.out;
  EXPECT_FALSE(contains(r.out, "(invalid"));
}

// `sph list` also shows what a scene can choose from, from the registry:
// every component of every kind with its one-line description.
TEST_F(Cli, ListShowsEveryRegisteredComponent) {
  const Result r = run("list");
  ASSERT_EQ(r.status, 0) << r.err;
  auto expect_all = [&](const auto& entries) {
    for (const auto& e : entries) {
      ASSERT_FALSE(e.description.empty()) << e.name;
      EXPECT_TRUE(contains(r.out, e.name)) << e.name << "\n" << r.out;
      EXPECT_TRUE(contains(r.out, e.description)) << e.name << "\n" << r.out;
    }
  };
  expect_all(sph::problem_generators());
  expect_all(sph::kernel_entries());
  expect_all(sph::integrator_entries());
  expect_all(sph::equation_of_state_entries());
  expect_all(sph::effect_entries());
}

TEST_F(Cli, DryRunPrintsTheResolvedSceneAndWritesNothing) {
  const fs::path out = dir() / "out";
  const Result r = run("run sod --dry-run --set kernel.name=quintic_spline --out " + quote(out));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "[density]\ntolerance = 1e-06\nmax_iterations = 50\n"));
  EXPECT_TRUE(contains(r.out, "[kernel]\nname = \"quintic_spline\"\neta = 1.05\n"));
  EXPECT_TRUE(contains(r.out, "[integrator]\nname = \"leapfrog\""));
  EXPECT_TRUE(contains(r.out, "dt_floor = 1e-12"));
  EXPECT_FALSE(fs::exists(out));
}

// sph diff: the same run twice is the same bit for bit; a run with another
// Courant number is not, and says which fields differ.
TEST_F(Cli, DiffTellsSameRunsFromDifferentOnes) {
  const std::string scene = "run sod --quiet --set problem.resolution=64 --set time.end=0.02 ";
  ASSERT_EQ(run(scene + "--out " + quote(dir() / "a")).status, 0);
  ASSERT_EQ(run(scene + "--out " + quote(dir() / "b")).status, 0);
  ASSERT_EQ(run(scene + "--set integrator.cfl=0.2 --out " + quote(dir() / "c")).status, 0);
  const std::string a = quote(dir() / "a" / "snapshot_0001.h5");
  const Result same = run("diff " + a + " " + quote(dir() / "b" / "snapshot_0001.h5"));
  EXPECT_EQ(same.status, 0) << same.out << same.err;
  EXPECT_TRUE(contains(same.out, "bit for bit")) << same.out;
  const Result other = run("diff " + a + " " + quote(dir() / "c" / "snapshot_0001.h5"));
  EXPECT_EQ(other.status, 1) << other.out << other.err;
  EXPECT_TRUE(contains(other.out, "differ: step, position, velocity")) << other.out;
  EXPECT_EQ(run("diff " + a + " " + quote(dir() / "missing.h5")).status, 1);
}

// `sph glass` writes a relaxed glass as initial conditions. A glass is
// near equilibrium: its density scatter (0.2% in 2D with the cubic spline)
// is 50-80x below the shaken lattice's it starts from (10-17%), and the
// velocities pressure noise drives grow as c times that scatter, so a glass
// at rest must stay at least 10x quieter than the shaken lattice
// (--max-steps 0) over the same time. Measured: max |v| 0.015 against 0.64.
TEST_F(Cli, GlassWritesInitialConditionsThatStayNearlyAtRest) {
  const auto quiet_run = [&](const std::string& file, const std::string& name) {
    const fs::path scene = dir() / (name + ".toml");
    write_file(scene, "[problem]\ngenerator = \"file\"\nfile = \"" + file +
                          "\"\ndimension = 2\n[time]\nend = 0.1\n[output]\nevery = 0.1\n"
                          "[kernel]\nname = \"cubic_spline\"\n[effects]\nenabled = []\n");
    const Result r = run("run " + quote(scene) + " --quiet --out " + quote(dir() / name));
    EXPECT_EQ(r.status, 0) << r.err;
    const auto end = sph::read_snapshot<2>(dir() / name / "snapshot_0001.h5");
    return end.particles.velocity.colwise().norm().maxCoeff();
  };
  const std::string glass = (dir() / "glass.h5").string();
  const Result made = run("glass --dimension 2 --per-axis 16 --out " + quote(glass));
  ASSERT_EQ(made.status, 0) << made.err;
  EXPECT_TRUE(contains(made.out, "Glass: 256 particles")) << made.out;
  const std::string shaken = (dir() / "shaken.h5").string();
  ASSERT_EQ(run("glass --dimension 2 --per-axis 16 --max-steps 0 --out " + quote(shaken)).status,
            0);
  const double v_glass = quiet_run(glass, "from_glass");
  const double v_shaken = quiet_run(shaken, "from_shaken");
  std::cout << "[glass] max |v| at t = 0.1: glass " << v_glass << ", shaken lattice " << v_shaken
            << "\n";
  EXPECT_LT(v_glass, 0.1 * v_shaken);
  // Bad input: one line, exit 2, and the existing file kept.
  const Result again = run("glass --dimension 2 --per-axis 16 --out " + quote(glass));
  EXPECT_EQ(again.status, 2);
  EXPECT_TRUE(contains(again.err, "exists; choose another --out")) << again.err;
  EXPECT_TRUE(fs::exists(glass));
  const Result flat = run("glass --dimension 1 --out " + quote(dir() / "flat.h5"));
  EXPECT_EQ(flat.status, 2);
  EXPECT_TRUE(contains(flat.err, "a glass is 2D or 3D")) << flat.err;
  const Result few = run("glass --per-axis 3 --out " + quote(dir() / "few.h5"));
  EXPECT_EQ(few.status, 2);
  EXPECT_TRUE(contains(few.err, "give at least 4 particles per axis")) << few.err;
}

TEST_F(Cli, SetOverridesAreTypeChecked) {
  const Result bad = run("run sod --dry-run --set kernel.eta=abc");
  EXPECT_EQ(bad.status, 2);
  EXPECT_TRUE(contains(bad.err, "kernel.eta"));
  EXPECT_TRUE(contains(bad.err, "'abc'"));
  EXPECT_TRUE(bad.out.empty()) << bad.out;

  const Result time = run("run sod --dry-run --set time.end=0.1");
  EXPECT_EQ(time.status, 0) << time.err;
  EXPECT_TRUE(contains(time.out, "[time]\nend = 0.1\n"));

  const Result unknown = run("run sod --dry-run --set kernel.etaa=1");
  EXPECT_EQ(unknown.status, 2);
  EXPECT_TRUE(contains(unknown.err, "did you mean 'kernel.eta'"));
}

TEST_F(Cli, SetCanEnableAnEffect) {
  const fs::path scene = dir() / "plain.toml";
  write_file(scene, "[problem]\ngenerator = \"shock_tube\"\nresolution = 80\n");
  const Result r =
      run("run " + quote(scene) + " --dry-run --set 'effects.enabled=[\"artificial_viscosity\"]'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "enabled = [\"artificial_viscosity\"]"));
  EXPECT_TRUE(contains(r.out, "[effects.artificial_viscosity]\nalpha = 1.0\n"));
}

// Pressure-energy SPH needs an ideal gas (P̄ smooths (γ-1) m u) and global
// steps (an inactive neighbour's P̄ would go stale): both refused in one line
// that names the way out, with nothing written.
TEST_F(Cli, PressureEnergyRefusesWhatItCannotRun) {
  const std::string pe = "run sod " + kTinyRun + " --set 'density.formulation=\"pressure_energy\"'";
  const Result isothermal =
      run(pe + " --set 'eos.name=\"isothermal\"' --out " + quote(dir() / "iso"));
  EXPECT_EQ(isothermal.status, 2) << isothermal.err;
  EXPECT_TRUE(contains(isothermal.err, "eos.name = \"ideal_gas\"")) << isothermal.err;
  EXPECT_FALSE(fs::exists(dir() / "iso"));
  const Result individual = run(
      pe + " --set 'integrator.leapfrog.time_steps=\"individual\"' --out " + quote(dir() / "ind"));
  EXPECT_EQ(individual.status, 2) << individual.err;
  EXPECT_TRUE(contains(individual.err, "integrator.leapfrog.time_steps = \"global\""))
      << individual.err;
  EXPECT_FALSE(fs::exists(dir() / "ind"));
  const Result unknown = run("run sod --dry-run --set 'density.formulation=\"pressure\"'");
  EXPECT_EQ(unknown.status, 2);
  EXPECT_TRUE(contains(unknown.err, "pressure_energy")) << unknown.err;
  const Result fine = run(pe + " --quiet --out " + quote(dir() / "pe"));
  ASSERT_EQ(fine.status, 0) << fine.err;
  // The snapshot says which scheme made it, and what its Pressures hold
  // (HDF5 stores the strings as they are).
  const std::string bytes = read_file(dir() / "pe" / "snapshot_0001.h5");
  EXPECT_TRUE(contains(bytes, "Pressure-energy SPH with grad-h terms"));
  EXPECT_TRUE(contains(bytes, "the kernel sum of (gamma - 1) m u"));
  EXPECT_FALSE(contains(bytes, "Density-energy SPH"));
}

// A bad scene (or bad override) exits 2 with the error on stderr, before
// anything is written: an existing folder stays byte-identical, a missing one
// is not created.
struct BadScene {
  const char* name;
  const char* toml;       // scene text ("" = problems/sod)
  const char* arguments;  // extra arguments
  std::vector<const char*> message;
};

class CliBadScene : public ::testing::TestWithParam<BadScene> {
 protected:
  TempDir temp{"bad_" + std::string(GetParam().name)};
  std::string scene_argument() {
    if (std::string(GetParam().toml).empty()) return "sod";
    const fs::path scene = temp.path() / "bad.toml";
    write_file(scene, GetParam().toml);
    return quote(scene);
  }
  void expect_error(const Result& r) {
    EXPECT_EQ(r.status, 2) << r.out << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_TRUE(contains(r.err, "error: "));
    for (const char* part : GetParam().message) EXPECT_TRUE(contains(r.err, part));
  }
};

TEST_P(CliBadScene, LeavesAnExistingOutputFolderUntouched) {
  const fs::path out = temp.path() / "existing";
  fs::create_directories(out / "sub");
  write_file(out / "snapshot_0000.h5", "an earlier run's snapshot");
  write_file(out / "statistics.csv", "time,step\n0,0\n");
  write_file(out / "notes.txt", "mine");
  write_file(out / "sub" / "summary.json", "{}");
  const auto before = folder_contents(out);
  const Result r = sph("run " + scene_argument() + " " + GetParam().arguments + " --out " +
                           quote(out) + " --overwrite --quiet",
                       temp.path());
  expect_error(r);
  EXPECT_EQ(folder_contents(out), before);
}

TEST_P(CliBadScene, CreatesNoOutputFolder) {
  const fs::path out = temp.path() / "absent";
  const Result r = sph(
      "run " + scene_argument() + " " + GetParam().arguments + " --out " + quote(out) + " --quiet",
      temp.path());
  expect_error(r);
  EXPECT_FALSE(fs::exists(out));
}

const char* const kMisspeltKey =
    "[problem]\ngenerator = \"shock_tube\"\nresolution = 80\n\n[kernel]\nname = "
    "\"cubic_spline\"\netaa = 1.2\n";

INSTANTIATE_TEST_SUITE_P(
    Scenes, CliBadScene,
    ::testing::Values(
        BadScene{"unknown_key",
                 kMisspeltKey,
                 "",
                 {"bad.toml:7", "'kernel.etaa'", "did you mean 'kernel.eta'"}},
        BadScene{"unknown_table",
                 "[problem]\ngenerator = \"shock_tube\"\n[kernal]\nname = \"cubic_spline\"\n",
                 "",
                 {"bad.toml:3", "[kernal]", "did you mean [kernel]"}},
        BadScene{"syntax",
                 "[problem]\ngenerator = \"shock_tube\"\nresolution = = 3\n",
                 "",
                 {"bad.toml:3:", "TOML syntax error"}},
        BadScene{"wrong_type",
                 "[problem]\ngenerator = \"shock_tube\"\n[eos]\ngamma = \"air\"\n",
                 "",
                 {"bad.toml:4", "'eos.gamma'", "\"air\"", "a number"}},
        BadScene{"gamma",
                 "[problem]\ngenerator = \"shock_tube\"\n[eos]\ngamma = 1.0\n",
                 "",
                 {"bad.toml:4", "'eos.gamma' is 1 but must be greater than 1"}},
        BadScene{"negative_density",
                 "[problem]\ngenerator = \"sound_wave\"\ndensity = -2.0\n",
                 "",
                 {"bad.toml:3", "'problem.density' is -2 but must be greater than 0"}},
        BadScene{"unknown_kernel",
                 "",
                 "--set kernel.name=gaussian",
                 {"'kernel.name' is 'gaussian'", "cubic_spline", "wendland_c6"}},
        BadScene{"eta", "", "--set kernel.eta=0", {"'kernel.eta' is 0 but must be greater than 0"}},
        BadScene{"unknown_effect",
                 "",
                 "--set 'effects.enabled=[\"magic\"]'",
                 {"'magic'", kEffectNames.c_str()}},
        BadScene{
            "effect_not_enabled",
            "[problem]\ngenerator = \"shock_tube\"\n[effects.artificial_viscosity]\nalpha = 1.0\n",
            "",
            {"bad.toml:3", "[effects.artificial_viscosity]", "not in effects.enabled",
             "known effects: artificial_viscosity"}},
        BadScene{"output_times",
                 "",
                 "--set 'output.times=[0.1, 0.05]'",
                 {"output.times must be increasing", "entry 1 is 0.05"}},
        BadScene{"resolution",
                 "",
                 "--set problem.resolution=100 --set time.end=0.01",
                 {"problem.resolution = 100", "whole"}},
        BadScene{"unknown_override", "", "--set no.such=1", {"unknown key 'no.such'"}}),
    [](const ::testing::TestParamInfo<BadScene>& info) { return std::string(info.param.name); });

TEST_F(Cli, UnknownSceneNameSuggestsTheNearest) {
  const Result r = run("run sodd --quiet --out " + quote(dir() / "out"));
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(contains(r.err, "did you mean 'sod'"));
  EXPECT_FALSE(fs::exists(dir() / "out"));
}

TEST_F(Cli, ExistingNonEmptyFolderNeedsOverwrite) {
  const fs::path out = dir() / "existing";
  fs::create_directories(out);
  write_file(out / "snapshot_0000.h5", "an earlier run's snapshot");
  write_file(out / "notes.txt", "mine");
  const auto before = folder_contents(out);
  const Result r = run("run sod " + kTinyRun + " --quiet --out " + quote(out));
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_TRUE(contains(r.err, out.string()));
  EXPECT_TRUE(contains(r.err, "--overwrite"));
  EXPECT_EQ(folder_contents(out), before);
}

TEST_F(Cli, OverwriteReplacesOnlyOwnOutputs) {
  const fs::path out = dir() / "existing";
  fs::create_directories(out);
  write_file(out / "snapshot_0007.h5", "stale");
  write_file(out / "notes.txt", "mine");
  const Result r = run("run sod " + kTinyRun + " --quiet --overwrite --out " + quote(out));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_FALSE(fs::exists(out / "snapshot_0007.h5"));
  EXPECT_EQ(read_file(out / "notes.txt"), "mine");
  EXPECT_TRUE(fs::exists(out / "snapshot_0001.h5"));
}

TEST_F(Cli, EmptyExistingFolderIsUsed) {
  const fs::path out = dir() / "empty";
  fs::create_directories(out);
  const Result r = run("run sod " + kTinyRun + " --quiet --out " + quote(out));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "snapshot_0001.h5"));
}

// One tiny Sod run shared by the tests of its outputs and of `sph compare`.
class CliRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    temp_ = new TempDir("run");
    result_ =
        new Result(sph("run sod " + kTinyRun + " --quiet --out " + quote(out()), temp_->path()));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete temp_;
  }
  static fs::path out() { return temp_->path() / "sod"; }
  static const Result& result() { return *result_; }
  Result run(const std::string& args) { return sph(args, temp_->path()); }

 private:
  static inline TempDir* temp_ = nullptr;
  static inline Result* result_ = nullptr;
};

TEST_F(CliRun, SucceedsAndPrintsTheErrors) {
  ASSERT_EQ(result().status, 0) << result().err;
  EXPECT_TRUE(contains(result().out, "Scene 'sod': 90 particles, 1D"));
  EXPECT_TRUE(std::regex_search(result().out, std::regex(R"(L1_density\s+[0-9.e-]+)")))
      << result().out;
  EXPECT_TRUE(contains(result().out, "L1_pressure"));
  EXPECT_TRUE(result().err.empty()) << result().err;
}

TEST_F(CliRun, WritesSnapshotsStatisticsSummaryAndScene) {
  ASSERT_EQ(result().status, 0) << result().err;
  for (const char* name :
       {"snapshot_0000.h5", "snapshot_0001.h5", "statistics.csv", "summary.json", "scene.toml"})
    EXPECT_TRUE(fs::is_regular_file(out() / name)) << name;
  EXPECT_FALSE(fs::exists(out() / "snapshot_0002.h5"));
  EXPECT_FALSE(fs::exists(out() / "failure.h5"));
  EXPECT_EQ(read_file(out() / "snapshot_0001.h5").substr(0, 8), "\x89HDF\r\n\x1a\n");
}

TEST_F(CliRun, StatisticsHaveTheDocumentedColumns) {
  ASSERT_EQ(result().status, 0) << result().err;
  std::istringstream csv(read_file(out() / "statistics.csv"));
  std::string header, row;
  std::getline(csv, header);
  EXPECT_EQ(header,
            "time,step,dt,mass,momentum_x,momentum_y,momentum_z,kinetic_energy,thermal_energy,"
            "total_energy,particle_updates,wall_seconds");
  int rows = 0;
  while (std::getline(csv, row)) {
    EXPECT_EQ(std::count(row.begin(), row.end(), ','), 11) << row;
    ++rows;
  }
  EXPECT_GE(rows, 2);  // the start and at least one step
}

TEST_F(CliRun, SummaryIsJsonWithTheErrors) {
  ASSERT_EQ(result().status, 0) << result().err;
  const std::string summary = read_file(out() / "summary.json");
  EXPECT_TRUE(is_json(summary)) << summary;
  EXPECT_TRUE(contains(summary, "\"scene\": \"sod\""));
  EXPECT_TRUE(contains(summary, "\"particles\": 90"));
  EXPECT_TRUE(contains(summary, "\"L1_density\": "));
}

// `sph --version`, summary.json and every snapshot's Code group carry the
// same provenance; only the start time differs from process to process.
TEST_F(CliRun, VersionAndSummaryShowTheSameProvenance) {
  ASSERT_EQ(result().status, 0) << result().err;
  const std::string summary = read_file(out() / "summary.json");
  const Result version = run("--version");
  ASSERT_EQ(version.status, 0) << version.err;
  std::istringstream lines(version.out);
  std::string line;
  std::getline(lines, line);  // "sph X.Y.Z"
  std::vector<std::string> keys;
  while (std::getline(lines, line)) {
    const auto colon = line.find(": ");
    ASSERT_NE(colon, std::string::npos) << line;
    const std::string key = line.substr(0, colon), value = line.substr(colon + 2);
    keys.push_back(key);
    EXPECT_FALSE(value.empty()) << key;
    if (key == "start_time")
      EXPECT_TRUE(std::regex_match(value, std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ)")))
          << value;
    else
      EXPECT_TRUE(contains(summary, sph::json_string(key) + ": " + sph::json_string(value)));
  }
  EXPECT_EQ(keys, (std::vector<std::string>{"version", "git_revision", "compiler", "compiler_flags",
                                            "build_type", "hdf5_version", "threads", "ranks",
                                            "mpi_library", "host", "start_time"}));
  EXPECT_TRUE(contains(summary, "\"start_time\": \""));
}

TEST_F(CliRun, XdmfDescribesEverySnapshotOfTheRun) {
  ASSERT_EQ(result().status, 0) << result().err;
  using sph::testing_support::shell_quote;
  std::string arguments = shell_quote((out() / "snapshots.xmf").string());
  for (const char* name : {"snapshot_0000.xmf", "snapshot_0001.xmf"}) {
    EXPECT_TRUE(fs::is_regular_file(out() / name)) << name;
    arguments += ' ';
    arguments += shell_quote((out() / name).string());
  }
  const auto r = sph::testing_support::run_python_check("check_xdmf.py", arguments);
  if (r.status == 77) GTEST_SKIP() << r.output;
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "snapshots.xmf: 2 grid(s)"));
}

// tools/sph_ascii.py: the columns splash reads, one row per particle.
TEST_F(CliRun, AsciiExportHasTheLabelledColumnsAndOneRowPerParticle) {
  ASSERT_EQ(result().status, 0) << result().err;
  using sph::testing_support::shell_quote;
  const auto r = sph::testing_support::run_command(
      sph::testing_support::python() + " " +
      shell_quote(std::string(SPH_PYTHON_TOOLS) + "/sph_ascii.py") + " " +
      shell_quote((out() / "snapshot_0001.h5").string()));
  ASSERT_EQ(r.status, 0) << r.output;
  std::istringstream text(read_file(out() / "snapshot_0001.txt"));
  std::string line;
  std::vector<std::string> header;
  int rows = 0;
  while (std::getline(text, line)) {
    if (line.rfind('#', 0) == 0) {
      header.push_back(line);
      continue;
    }
    std::istringstream row(line);
    std::vector<double> values{std::istream_iterator<double>(row), std::istream_iterator<double>()};
    EXPECT_EQ(values.size(), 8u) << line;
    if (rows == 0) {
      EXPECT_GT(values[3], 0.0) << "h";
    }
    ++rows;
  }
  EXPECT_EQ(rows, 90);
  ASSERT_EQ(header.size(), 4u);
  EXPECT_TRUE(contains(header[0], "1.00000000000000002e-02  time"));
  EXPECT_TRUE(contains(header[3], "x  vx  m  h  rho  u  P  id"));
}

TEST_F(CliRun, SplashReadsTheAsciiExport) {
  ASSERT_EQ(result().status, 0) << result().err;
  using sph::testing_support::shell_quote;
  if (std::system("command -v splash >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "splash is not installed (Debian package splash)";
  const auto exported = sph::testing_support::run_command(
      sph::testing_support::python() + " " +
      shell_quote(std::string(SPH_PYTHON_TOOLS) + "/sph_ascii.py") + " " +
      shell_quote((out() / "snapshot_0001.h5").string()));
  ASSERT_EQ(exported.status, 0) << exported.output;
  const auto r = sph::testing_support::run_command(
      "cd " + shell_quote(out().string()) +
      " && splash -ascii snapshot_0001.txt -x x -y rho -dev /null </dev/null");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(contains(r.output, "npts = 90, ncols = 8"));
  EXPECT_TRUE(contains(r.output, "Assuming density in column  5, mass in  3, h in  4"));
  EXPECT_TRUE(contains(r.output, "t =     0.01"));
}

TEST_F(CliRun, SceneFileIsTheResolvedScene) {
  ASSERT_EQ(result().status, 0) << result().err;
  const std::string scene = read_file(out() / "scene.toml");
  EXPECT_TRUE(contains(scene, "[time]\nend = 0.01\n"));
  EXPECT_TRUE(contains(scene, "resolution = 80\n"));
  EXPECT_TRUE(contains(scene, "tolerance = 1e-06\n"));
  // It runs as a scene of its own.
  const Result again = run("run " + quote(out() / "scene.toml") + " --dry-run");
  EXPECT_EQ(again.status, 0) << again.err;
}

TEST_F(CliRun, CompareAsJson) {
  ASSERT_EQ(result().status, 0) << result().err;
  const fs::path snapshot = out() / "snapshot_0001.h5";
  const Result r = run("compare " + quote(snapshot) + " --format json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(is_json(r.out)) << r.out;
  EXPECT_TRUE(contains(r.out, "\"scene\": \"sod\""));
  EXPECT_TRUE(contains(r.out, "\"time\": 0.01"));
  EXPECT_TRUE(contains(r.out, "\"exact_solution\": true"));
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"("errors": \{[^}]*"L1_density": [0-9.e-]+)")))
      << r.out;
}

TEST_F(CliRun, CompareAsTableMatchesTheRun) {
  ASSERT_EQ(result().status, 0) << result().err;
  const Result r = run("compare " + quote(out() / "snapshot_0001.h5"));
  ASSERT_EQ(r.status, 0) << r.err;
  std::smatch in_run, in_compare;
  const std::regex l1(R"(L1_density\s+([0-9.e-]+))");
  ASSERT_TRUE(std::regex_search(result().out, in_run, l1));
  ASSERT_TRUE(std::regex_search(r.out, in_compare, l1)) << r.out;
  EXPECT_EQ(in_run[1], in_compare[1]);
}

TEST_F(CliRun, CompareWritesTheExactProfile) {
  ASSERT_EQ(result().status, 0) << result().err;
  const fs::path csv = out().parent_path() / "profile.csv";
  const Result r =
      run("compare " + quote(out() / "snapshot_0001.h5") + " --samples 50 --profile " + quote(csv));
  ASSERT_EQ(r.status, 0) << r.err;
  std::istringstream lines(read_file(csv));
  std::string header, row;
  std::getline(lines, header);
  EXPECT_EQ(header, "x,density,velocity,pressure,internal_energy");
  int rows = 0;
  while (std::getline(lines, row)) {
    EXPECT_EQ(std::count(row.begin(), row.end(), ','), 4) << row;
    ++rows;
  }
  EXPECT_EQ(rows, 50);
}

TEST_F(Cli, CompareRejectsAFileThatIsNotHdf5) {
  const fs::path file = dir() / "not_a_snapshot.h5";
  write_file(file, "[problem]\ngenerator = \"shock_tube\"\n");
  const Result r = run("compare " + quote(file) + " --format json");
  EXPECT_NE(r.status, 0);
  EXPECT_TRUE(contains(r.err, file.string()));
  EXPECT_TRUE(contains(r.err, "not an HDF5 file"));
}

TEST_F(Cli, CompareRejectsAMissingFile) {
  const fs::path file = dir() / "missing.h5";
  const Result r = run("compare " + quote(file));
  EXPECT_NE(r.status, 0);
  EXPECT_TRUE(contains(r.err, file.string()));
  EXPECT_TRUE(contains(r.err, "does not exist"));
}

// A batch job (stdout not a terminal) logs the banner first, then a line per
// snapshot, then the summary; the banner names what a reader needs to know.
TEST_F(Cli, BatchLogStartsWithTheBannerAndHasALinePerSnapshot) {
  const Result r = run("run sod " + kTinyRun + " --set output.every=0.005 --threads 2 --out " +
                       quote(dir() / "out"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.rfind(std::string("sph ") + SPH_VERSION, 0), 0u) << r.out;
  for (const char* item : {"scene 'sod'", "1D, N = 90", "cubic_spline", "leapfrog",
                           "artificial_viscosity", "threads     2"})
    EXPECT_TRUE(contains(r.out, item)) << item << "\n" << r.out;
  const auto banner_end = r.out.find("  output ");
  const auto first = r.out.find("wrote snapshot_0000.h5");
  const auto last = r.out.find("wrote snapshot_0002.h5");
  const auto summary = r.out.find("Scene 'sod': 90 particles");
  ASSERT_NE(first, std::string::npos) << r.out;
  ASSERT_NE(last, std::string::npos) << r.out;
  EXPECT_LT(banner_end, first);
  EXPECT_LT(first, r.out.find("wrote snapshot_0001.h5"));
  EXPECT_LT(last, summary);
  EXPECT_TRUE(contains(r.out.substr(last), "ETA")) << r.out;
}

TEST_F(Cli, LogIntervalZeroLogsEveryStep) {
  const Result r = run("run sod " + kTinyRun + " --log-interval 0 --out " + quote(dir() / "out"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "step 1  t ")) << r.out;
  EXPECT_TRUE(contains(r.out, "step 2  t ")) << r.out;
  const Result quiet =
      run("run sod " + kTinyRun + " --quiet --log-interval 0 --out " + quote(dir() / "quiet"));
  ASSERT_EQ(quiet.status, 0) << quiet.err;
  EXPECT_FALSE(contains(quiet.out, "step 1  t ")) << quiet.out;
  EXPECT_FALSE(contains(quiet.out, "wrote snapshot")) << quiet.out;
}

TEST_F(Cli, ThreadsAreSetAndRecordedInTheSummary) {
  for (const char* threads : {"1", "2"}) {
    const fs::path out = dir() / threads;
    const Result r =
        run("run sod " + kTinyRun + " --quiet --threads " + threads + " --out " + quote(out));
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(
        contains(read_file(out / "summary.json"), std::string("\"threads\": \"") + threads + "\""))
        << read_file(out / "summary.json");
  }
}

TEST_F(Cli, BadThreadsOrLogIntervalExitTwoAndWriteNothing) {
  for (const char* bad : {"--threads 0", "--threads two", "--log-interval -1"}) {
    const Result r = run("run sod " + kTinyRun + " " + bad + " --out " + quote(dir() / "out"));
    EXPECT_EQ(r.status, 2) << bad;
    EXPECT_TRUE(contains(r.err, std::string(bad).substr(0, std::string(bad).find(' '))))
        << bad << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir() / "out")) << bad;
  }
}

// `sph map` interpolates with the snapshot's kernel: a 2D uniform box maps
// to its density everywhere; a 1D snapshot or a slice outside the box is
// refused with exit 2.
TEST_F(Cli, MapOfAUniform2DBoxIsFlatAndBadRequestsExitTwo) {
  const fs::path scene = dir() / "box.toml";
  write_file(scene,
             "[problem]\ngenerator = \"uniform_box\"\ndimension = 2\nresolution = 16\n"
             "density = 2.0\n[time]\nend = 0.001\n[output]\nevery = 0\n");
  ASSERT_EQ(run("run " + quote(scene) + " --quiet --out " + quote(dir() / "box")).status, 0);
  const fs::path grid = dir() / "map.txt";
  const Result r =
      run("map " + quote(dir() / "box" / "snapshot_0001.h5") + " --pixels 20 --out " + quote(grid));
  ASSERT_EQ(r.status, 0) << r.err;
  std::istringstream lines(read_file(grid));
  std::string header;
  std::getline(lines, header);
  EXPECT_TRUE(contains(header, "field=density dimension=2")) << header;
  EXPECT_TRUE(contains(header, "nx=20 ny=20")) << header;
  int count = 0;
  double value = 0;
  while (lines >> value) {
    EXPECT_NEAR(value, 2.0, 0.02);
    ++count;
  }
  EXPECT_EQ(count, 400);

  ASSERT_EQ(run("run sod " + kTinyRun + " --quiet --out " + quote(dir() / "sod")).status, 0);
  const Result one_d =
      run("map " + quote(dir() / "sod" / "snapshot_0001.h5") + " --out " + quote(dir() / "m1.txt"));
  EXPECT_EQ(one_d.status, 2);
  EXPECT_TRUE(contains(one_d.err, "2D or 3D")) << one_d.err;
  const Result bad_field = run("map " + quote(dir() / "box" / "snapshot_0001.h5") +
                               " --field colour --out " + quote(dir() / "m2.txt"));
  EXPECT_EQ(bad_field.status, 2);
  EXPECT_TRUE(contains(bad_field.err, "density")) << bad_field.err;
}

}  // namespace
