// One run of a scene: the initial state (from its generator or a restart
// snapshot), the right-hand side and integrator it names, and the output
// schedule (atomic snapshots, statistics.csv, summary.json, a progress line).
// A failure (non-physical state, h that cannot be found, step collapse)
// writes a diagnostic snapshot beside the earlier ones and rethrows.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "sph/problems.hpp"
#include "sph/scene.hpp"

namespace sph {

struct RunOptions {
  std::filesystem::path out_dir;
  bool overwrite = false;
  bool quiet = false;
  double heartbeat_seconds = 60;  // off a terminal, a progress line at least this often
  std::optional<std::filesystem::path> restart;
  bool write_initial_snapshot = true;
};

struct RunResult {
  double wall_seconds = 0;
  std::int64_t steps = 0;
  double end_time = 0;
  std::size_t particles = 0;
  double energy_error = 0;        // |E_end - E_start| / |E_start|
  double momentum_error = 0;      // max_k |P_k,end - P_k,start| / Σ m |v|
  std::vector<std::pair<std::string, double>> counters;
  std::optional<Comparison> comparison;
  std::vector<std::filesystem::path> snapshots;
};

// Prepares `out_dir`: refuses an existing non-empty folder unless overwrite,
// in which case only this program's own outputs in it are removed — except,
// when a run continues in its own folder from snapshot number keep_through,
// the snapshots up to it, statistics.csv (appended to) and scene.toml.
void prepare_output_directory(const std::filesystem::path& out_dir, bool overwrite,
                              std::optional<int> keep_through = std::nullopt);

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
