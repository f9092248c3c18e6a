// Test support: running the Python checks in tests/python/ (yt, swiftsimio's
// way of reading, XDMF, ParaView) and the sph command line. A check that
// exits 77 could not run (a module missing) and the test skips with its reason.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace sph::testing_support {

inline std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

struct CommandResult {
  int status;          // exit status, -1 if the command did not exit normally
  std::string output;  // stdout and stderr
};

inline CommandResult run_command(const std::string& command) {
  CommandResult r{-1, ""};
  std::FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) r.output += buffer;
  const int status = ::pclose(pipe);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// Debian's interpreter carries python3-h5py and python3-yt; a pyenv or venv
// python3 first on PATH usually does not.
inline const std::string& python() {
  static const std::string interpreter =
      std::system("/usr/bin/python3 -c 'import h5py' >/dev/null 2>&1") == 0 ? "/usr/bin/python3"
                                                                            : "python3";
  return interpreter;
}

// Runs tests/python/SCRIPT with the arguments (already quoted).
inline CommandResult run_python_check(const std::string& script, const std::string& arguments) {
  const std::filesystem::path path = std::filesystem::path(SPH_PYTHON_TESTS) / script;
  return run_command(python() + " " + shell_quote(path.string()) + " " + arguments);
}

// Skips the test when the check could not run; otherwise expects success.
#define SPH_EXPECT_PYTHON_CHECK_PASSES(result)      \
  do {                                              \
    const auto& r_ = (result);                      \
    if (r_.status == 77) GTEST_SKIP() << r_.output; \
    EXPECT_EQ(r_.status, 0) << r_.output;           \
  } while (false)

}  // namespace sph::testing_support
