// Test support: run a scene in-process into a fresh temporary folder.
#pragma once

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "sph/scene.hpp"
#include "sph/simulation.hpp"
#include "sph/snapshot.hpp"

namespace sph::testing_support {

// A folder under the system temp dir, emptied now and removed on scope exit.
class TempFolder {
 public:
  explicit TempFolder(const std::string& name)
      : path_(std::filesystem::temp_directory_path() / ("sph_test_" + name)) {
    std::filesystem::remove_all(path_);
  }
  ~TempFolder() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline Scene named_scene(const std::string& name, const std::vector<std::string>& overrides) {
  return load_scene(find_scene_file(name), overrides);
}

inline RunResult run_in(const Scene& scene, const std::filesystem::path& out,
                        std::optional<std::filesystem::path> restart = std::nullopt) {
  RunOptions options;
  options.out_dir = out;
  options.overwrite = true;
  options.quiet = true;
  options.restart = restart;
  return run_scene(scene, options);
}

// The last snapshot of a run to its end, and of the same run continued from
// its snapshot number `from` (in folders named after `tag`): for the tests
// that a continuation ends bit for bit where the run does.
template <int D>
std::pair<Snapshot<D>, Snapshot<D>> uninterrupted_and_resumed(const Scene& scene,
                                                              const std::string& tag,
                                                              std::size_t from = 1) {
  TempFolder whole(tag + "_whole"), part(tag + "_part");
  const RunResult uninterrupted = run_in(scene, whole.path());
  const RunResult resumed = run_in(scene, part.path(), uninterrupted.snapshots.at(from));
  return {read_snapshot<D>(uninterrupted.snapshots.back()),
          read_snapshot<D>(resumed.snapshots.back())};
}

// A named metric of a comparison, NaN if it has none (every bound then fails).
inline double metric(const Comparison& c, const std::string& name) {
  for (const auto& m : c.metrics)
    if (m.name == name) return m.value;
  return std::nan("");
}

inline double metric(const RunResult& r, const std::string& name) {
  return r.comparison ? metric(*r.comparison, name) : std::nan("");
}

}  // namespace sph::testing_support
