// Test support: run the real `sph` binary as a user would, without a shell
// (so an argument may hold a newline), with a time limit and optionally a
// file-size limit that stands in for a full disk.
#pragma once

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace sph::testing_support {

struct ProcessResult {
  int exit_code = -1;  // -1 unless the process exited
  int signal = 0;      // the signal that ended it, 0 if none
  bool timed_out = false;
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

struct ProcessOptions {
  double timeout_seconds = 60;
  long file_size_limit = -1;  // bytes; -1 for none
};

// Starts `argv` (argv[0] is the program) with stdout and stderr going to
// files under `scratch`, which must exist; returns at once.
inline pid_t start_process(const std::vector<std::string>& argv,
                           const std::filesystem::path& scratch,
                           const ProcessOptions& options = {}) {
  const auto out_path = scratch / "stdout.txt", err_path = scratch / "stderr.txt";
  std::fflush(nullptr);  // or the child writes the parent's buffered output again
  const pid_t child = ::fork();
  if (child == 0) {
    if (!std::freopen(out_path.c_str(), "w", stdout) ||
        !std::freopen(err_path.c_str(), "w", stderr) || !std::freopen("/dev/null", "r", stdin))
      ::_exit(126);
    if (options.file_size_limit >= 0) {
      // write() past the limit then fails with EFBIG, as on a full disk.
      ::signal(SIGXFSZ, SIG_IGN);
      const rlim_t limit = static_cast<rlim_t>(options.file_size_limit);
      const rlimit r{limit, limit};
      if (::setrlimit(RLIMIT_FSIZE, &r) != 0) ::_exit(126);
    }
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  return child;
}

// Runs `argv` as start_process does and waits, at most options.timeout_seconds.
inline ProcessResult run_process(const std::vector<std::string>& argv,
                                 const std::filesystem::path& scratch,
                                 const ProcessOptions& options = {}) {
  const auto out_path = scratch / "stdout.txt", err_path = scratch / "stderr.txt";
  const pid_t child = start_process(argv, scratch, options);
  ProcessResult r;
  int status = 0;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(options.timeout_seconds);
  while (::waitpid(child, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      r.timed_out = true;
      ::kill(child, SIGKILL);
      ::waitpid(child, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status) && !r.timed_out) r.signal = WTERMSIG(status);
  r.out = slurp(out_path);
  r.err = slurp(err_path);
  std::filesystem::remove(out_path);
  std::filesystem::remove(err_path);
  return r;
}

// A fresh folder per test and process, removed on scope exit.
class ScratchFolder {
 public:
  explicit ScratchFolder(const std::string& tag)
      : path_(std::filesystem::temp_directory_path() /
              ("sph_test_" + tag + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace sph::testing_support
