// One run of a scene, as a short loop: the starting state (from its
// generator or a restart snapshot), the solver it names (solver.hpp), the
// output schedule and what is written (run_outputs.hpp), the progress log
// (run_log.hpp). A failure (non-physical state, h that cannot be found, step
// collapse) writes a diagnostic snapshot beside the earlier ones and
// rethrows.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "sph/problems.hpp"
#include "sph/run_outputs.hpp"
#include "sph/scene.hpp"

namespace sph {

// Dispatches on scene.dimension.
RunResult run_scene(const Scene& scene, const RunOptions& options);

// Reads a snapshot, resolves the scene stored in it, and compares with the
// exact solution (nullopt when the scene's problem has none).
struct SnapshotComparison {
  std::string scene_name;
  std::string generator;
  int dimension = 1;
  double time = 0;
  std::size_t particles = 0;
  std::optional<Comparison> comparison;
};
SnapshotComparison compare_snapshot(const std::filesystem::path& snapshot,
                                    std::optional<std::filesystem::path> profile_csv = {},
                                    int profile_samples = 1000);

}  // namespace sph
