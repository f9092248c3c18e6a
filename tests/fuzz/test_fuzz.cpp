// Fuzzing the command line (issue 14): mutated scenes and --set strings,
// each of which is bad input. Every case must end with exit 2 and one line
// on stderr that names the key (or file:line for TOML syntax), with no
// signal, no hang and nothing written. The seed is fixed so that a failure
// reproduces; SPH_FUZZ_SEED and SPH_FUZZ_CASES pick others (for a run with
// mutations this suite has not seen).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "../support/messages.hpp"
#include "../support/process.hpp"

namespace fs = std::filesystem;

namespace {

using sph::testing_support::ProcessOptions;
using sph::testing_support::ProcessResult;
using sph::testing_support::ScratchFolder;
using sph::testing_support::slurp;

enum class Kind { real, integer, choice, text, triple, times, effects, boolean };

struct Key {
  const char* path;
  Kind kind;
};

// The keys of problems/sod.toml's schema (its effects enabled), by kind.
const std::vector<Key> kKeys{
    {"problem.resolution", Kind::real},
    {"problem.jitter", Kind::real},
    {"problem.length", Kind::real},
    {"problem.interface", Kind::real},
    {"time.end", Kind::real},
    {"time.dt_floor", Kind::real},
    {"output.every", Kind::real},
    {"kernel.eta", Kind::real},
    {"density.tolerance", Kind::real},
    {"density.list_skin", Kind::real},
    {"integrator.cfl", Kind::real},
    {"integrator.force_factor", Kind::real},
    {"integrator.fixed_dt", Kind::real},
    {"integrator.arkode.rtol", Kind::real},
    {"integrator.arkode.atol", Kind::real},
    {"eos.gamma", Kind::real},
    {"eos.sound_speed", Kind::real},
    {"effects.artificial_viscosity.alpha", Kind::real},
    {"effects.artificial_viscosity.beta", Kind::real},
    {"effects.artificial_viscosity.alpha_min", Kind::real},
    {"effects.artificial_viscosity.alpha_max", Kind::real},
    {"effects.artificial_viscosity.decay", Kind::real},
    {"effects.artificial_conductivity.alpha_u", Kind::real},
    {"limits.max_output_gb", Kind::real},
    {"problem.dimension", Kind::integer},
    {"problem.seed", Kind::integer},
    {"problem.transverse_layers", Kind::integer},
    {"time.max_steps", Kind::integer},
    {"output.statistics_every", Kind::integer},
    {"density.max_iterations", Kind::integer},
    {"integrator.arkode.max_steps", Kind::integer},
    {"limits.max_particles", Kind::integer},
    {"limits.max_snapshots", Kind::integer},
    {"problem.generator", Kind::choice},
    {"kernel.name", Kind::choice},
    {"integrator.name", Kind::choice},
    {"integrator.arkode.method", Kind::choice},
    {"eos.name", Kind::choice},
    {"effects.artificial_viscosity.switch", Kind::choice},
    {"problem.description", Kind::text},
    {"problem.left", Kind::triple},
    {"problem.right", Kind::triple},
    {"output.times", Kind::times},
    {"effects.enabled", Kind::effects},
    {"effects.artificial_viscosity.balsara", Kind::boolean},
};

// Values that are wrong for every key of a kind: not finite, too large for
// any range, of another type, or outside the choices.
std::vector<std::string> bad_values(Kind kind) {
  switch (kind) {
    case Kind::real:
      return {"inf",     "-inf", "nan",   "+nan",    "1e308",      "-1e308", "1e101",
              "\"1.0\"", "true", "[1.0]", "{x = 1}", "1979-05-27", "-1e101", "9.9e307"};
    case Kind::integer:
      return {"1.5", "\"3\"", "-9223372036854775808", "9223372036854775808", "inf", "nan", "true",
              "[1]", "-1"};
    case Kind::choice:
      return {"1", "true", "[\"cubic_spline\"]", "\"\"", "zz_none_of_these"};
    case Kind::text:
      return {};  // any string is a description; only line breaks and nesting are wrong
    case Kind::triple:
      return {"[1.0, inf, 1.0]",   "[1.0, 0.0]",      "[1.0, \"a\", 1.0]", "1.0",
              "[1.0, 0.0, 1e308]", "[nan, 0.0, 1.0]", "[-1.0, 0.0, 1.0]",  "[1.0, 0.0, -1.0]"};
    case Kind::times:
      return {"[0.5]", "[inf]", "[0.1, 0.05]", "\"x\"", "[0.0]", "[nan]", "[1e308]"};
    case Kind::effects:
      return {"[\"nonsense\"]", "\"artificial_viscosity\"", "[1]", "[true]"};
    case Kind::boolean:
      return {"1", "\"yes\"", "nan", "[true]"};
  }
  return {};
}

struct Case {
  std::vector<std::string> args;  // after "run"
  std::string expect;             // in the message
  std::string scene_text;         // a scene file to write, if not empty
  std::string or_expect = {};     // in the message instead (a line, for TOML syntax)
};

class Fuzzer {
 public:
  explicit Fuzzer(std::uint64_t seed) : random_(seed) {}

  std::size_t pick(std::size_t n) {
    return std::uniform_int_distribution<std::size_t>(0, n - 1)(random_);
  }
  template <class T>
  const T& pick_of(const std::vector<T>& v) {
    return v[pick(v.size())];
  }

  // A value that is wrong for `key` whatever the key, or "" if none.
  std::string wrong_value(const Key& key) {
    const int shape = static_cast<int>(pick(10));
    if (shape == 0) return std::string(static_cast<std::size_t>(20 + pick(20000)), '[');
    if (shape == 1) {
      std::string nested;
      for (std::size_t k = 0, n = 20 + pick(3000); k < n; ++k) nested += "{a = ";
      return nested + "1";
    }
    const auto values = bad_values(key.kind);
    if (values.empty()) return std::string(static_cast<std::size_t>(20 + pick(5000)), '[');
    return pick_of(values);
  }

  Case set_case() {
    const Key& key = pick_of(kKeys);
    const int kind = static_cast<int>(pick(10));
    if (kind == 0) {  // a misspelt key
      std::string typo = key.path;
      typo.insert(typo.begin() + static_cast<long>(1 + pick(typo.size() - 1)),
                  static_cast<char>('a' + pick(26)));
      return {{"--set", typo + "=1.0"}, "'" + typo + "'", ""};
    }
    if (kind == 1)  // a line break, before or inside the value
      return {{"--set", std::string(key.path) + "=" + (pick(2) ? "1.0\n2.0" : "\n")}, key.path, ""};
    return {{"--set", std::string(key.path) + "=" + wrong_value(key)}, key.path, ""};
  }

  // sod.toml with one thing wrong in it.
  Case file_case(const std::string& sod, const std::string& file_name) {
    std::vector<std::string> lines;
    {
      std::istringstream in(sod);
      for (std::string line; std::getline(in, line);) lines.push_back(line);
    }
    auto text = [&] {
      std::string out;
      for (const auto& l : lines) out += l + "\n";
      return out;
    };
    // Where each key of the file is: table.key -> line index.
    std::vector<std::pair<std::string, std::size_t>> keys;
    std::string table;
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const std::string& l = lines[i];
      if (l.rfind('[', 0) == 0)
        table = l.substr(1, l.find(']') - 1);
      else if (const auto eq = l.find(" = "); eq != std::string::npos && l[0] != '#')
        keys.emplace_back(table + "." + l.substr(0, l.find_first_of(" =")), i);
    }
    const std::string at = file_name + ":";
    switch (pick(7)) {
      case 0:
      case 1:
      case 2: {  // a wrong value for a key in the file
        const auto& [path, line] = pick_of(keys);
        const Key* key = nullptr;
        for (const auto& k : kKeys)
          if (path == k.path) key = &k;
        std::string value = key ? wrong_value(*key) : "1.0 2.0";
        // Nested lists and tables are closed here, so that the nesting, not
        // the syntax, is what is wrong; the message then names the line.
        const bool lists = value.find_first_not_of('[') == std::string::npos;
        const bool tables = value.rfind("{a = {a = ", 0) == 0;
        if (lists) value += std::string(value.size(), ']');
        if (tables) value += std::string(value.size() / 5, '}');
        const bool syntax = !key || lists || tables;
        const std::string& l = lines[line];
        lines[line] = l.substr(0, l.find(" = ")) + " = " + value;
        // A value that is not TOML at all (a bare word, an integer beyond 64
        // bits) is a syntax error that names file:line:column.
        return {{},
                syntax ? at + std::to_string(line + 1) : path,
                text(),
                at + std::to_string(line + 1) + ":"};
      }
      case 3: {  // an unknown key after a table header
        const auto& [path, line] = pick_of(keys);
        const std::string table_of = path.substr(0, path.rfind('.'));
        const std::string name = "zz_" + std::to_string(pick(1000));
        std::size_t header = line;
        while (lines[header].rfind('[', 0) != 0) --header;
        lines.insert(lines.begin() + static_cast<long>(header + 1), name + " = 1.0");
        return {{}, table_of + "." + name, text()};
      }
      case 4: {  // deeply nested tables
        std::string header = "[a";
        for (std::size_t k = 0, n = 20 + pick(50000); k < n; ++k) header += ".a";
        lines.push_back(header + "]");
        return {{}, at + std::to_string(lines.size()), text()};
      }
      case 5: {  // a key given twice: a TOML syntax error at file:line:column
        const auto& [path, line] = pick_of(keys);
        lines.insert(lines.begin() + static_cast<long>(line + 1), lines[line]);
        return {{}, at + std::to_string(line + 2) + ":", text()};
      }
      default: {  // no generator
        for (auto& l : lines)
          if (l.rfind("generator", 0) == 0) l = "# " + l;
        return {{}, "problem.generator", text()};
      }
    }
  }

 private:
  std::mt19937_64 random_;
};

std::uint64_t env_or(const char* name, std::uint64_t fallback) {
  const char* value = std::getenv(name);
  return value ? std::strtoull(value, nullptr, 10) : fallback;
}

TEST(Fuzz, EveryBadSceneOrSetGivesExitTwoWithOneLineNamingTheKey) {
  const std::uint64_t seed = env_or("SPH_FUZZ_SEED", 20261215);
  const std::size_t cases = env_or("SPH_FUZZ_CASES", 320);
  ScratchFolder scratch("fuzz");
  const std::string sod = slurp(fs::path(SPH_SOURCE_DIR) / "problems" / "sod.toml");
  Fuzzer fuzzer(seed);
  int failures = 0;
  for (std::size_t n = 0; n < cases && failures < 10; ++n) {
    const std::string file_name = "fuzz_" + std::to_string(n) + ".toml";
    const bool from_file = n % 2 == 1;
    const Case c = from_file ? fuzzer.file_case(sod, file_name) : fuzzer.set_case();
    const fs::path scene = scratch.path() / file_name, out = scratch.path() / "out";
    if (from_file) std::ofstream(scene) << c.scene_text;
    std::vector<std::string> argv{SPH_BINARY, "run",        from_file ? scene.string() : "sod",
                                  "--out",    out.string(), "--quiet"};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    const ProcessResult r =
        sph::testing_support::run_process(argv, scratch.path(), ProcessOptions{30, -1});
    const auto newlines = std::count(r.err.begin(), r.err.end(), '\n');
    const bool ok = !r.timed_out && r.signal == 0 && r.exit_code == 2 && newlines == 1 &&
                    r.err.rfind("error: ", 0) == 0 &&
                    (r.err.find(c.expect) != std::string::npos ||
                     (!c.or_expect.empty() && r.err.find(c.or_expect) != std::string::npos)) &&
                    !fs::exists(out);
    if (!ok) {
      ++failures;
      ADD_FAILURE() << "case " << n << " (seed " << seed << "): exit " << r.exit_code << ", signal "
                    << r.signal << (r.timed_out ? ", timed out" : "")
                    << (fs::exists(out) ? ", wrote " + out.string() : "") << "; expected '"
                    << c.expect << "' in one line; stderr: " << r.err.substr(0, 400)
                    << "\nargs: " << (c.args.empty() ? file_name : c.args.back().substr(0, 200));
      if (from_file)
        fs::copy_file(scene, fs::temp_directory_path() / ("sph_fuzz_failed_" + file_name),
                      fs::copy_options::overwrite_existing);
    }
    std::error_code ec;
    fs::remove_all(out, ec);
    fs::remove(scene, ec);
  }
}

}  // namespace
