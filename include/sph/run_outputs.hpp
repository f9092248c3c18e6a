// What a run leaves in its output folder, and the rules for the folder:
//   - the folder policy: an existing non-empty folder is refused unless
//     --overwrite, which removes only this program's own outputs; a run that
//     continues from a snapshot in its own folder keeps what came before it;
//   - scene.toml, the resolved scene, written whole or not at all;
//   - statistics.csv, one row per statistics step, flushed as it grows and
//     on disk before any snapshot that follows it (cut back to the restart
//     step when a run continues in place);
//   - snapshot_NNNN.h5 (atomic) and the XDMF series snapshots.xmf;
//   - failure.h5, a diagnostic snapshot marked as mid-step;
//   - summary.json, with the integrator's own settings and counters.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sph/domain.hpp"
#include "sph/integrate.hpp"
#include "sph/particles.hpp"
#include "sph/problems.hpp"
#include "sph/right_hand_side.hpp"
#include "sph/scene.hpp"
#include "sph/snapshot.hpp"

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
  double energy_error = 0;    // |E_end - E_start| / |E_start|
  double momentum_error = 0;  // max_k |P_k,end - P_k,start| / Σ m |v|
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

// "snapshot_0007.h5"
std::string snapshot_name(int index);
// What every snapshot of a scene records beside its particles (its run
// summary is the caller's).
SnapshotInfo snapshot_info(const Scene& scene, double time, std::int64_t step);

template <int D>
class RunOutputs {
 public:
  // Prepares the folder, writes scene.toml and opens statistics.csv. When
  // the run continues in its own folder from snapshot keep_through (at step
  // restart_step), statistics.csv is cut back to that step and appended to.
  RunOutputs(const Scene& scene, const std::filesystem::path& out_dir, bool overwrite,
             std::optional<int> keep_through, std::int64_t restart_step);

  // Whether statistics.csv already holds the row of the restart step.
  bool has_restart_row() const { return has_restart_row_; }
  // One row: the time, step, dt, conserved totals, the particle updates
  // since the row before (N per global step; the active particles with
  // individual steps) and wall time.
  void statistics(double time, std::int64_t step, double dt, const Totals& totals,
                  std::int64_t particle_updates, double wall_seconds);
  // Writes snapshot `index` (statistics first reach the disk) and the series.
  std::filesystem::path snapshot(int index, const Particles<D>& particles, const Domain<D>& domain,
                                 double time, std::int64_t step, const Integrator<D>& integrator,
                                 double wall_seconds);
  // A snapshot that every rank of a distributed run writes at once
  // (write_snapshot_collective), in two halves on rank 0: where it goes and
  // what its records say (statistics first reach the disk), then, after the
  // ranks wrote it, published under its name with the series updated.
  struct Collective {
    std::filesystem::path path, temporary;
    std::vector<std::pair<std::string, double>> run_summary;
  };
  Collective begin_collective_snapshot(int index, const Integrator<D>& integrator,
                                       double wall_seconds);
  void end_collective_snapshot(const Collective& snapshot);
  // The diagnostic snapshot of a failed run; reports on stderr, never throws.
  void failure(const Particles<D>& particles, const Domain<D>& domain, double time,
               std::int64_t step, const Integrator<D>& integrator) noexcept;
  // summary.json: the scene's choices, the result, the integrator's settings
  // and counters, the errors against the exact solution and the provenance.
  void summary(const RunResult& result, const Integrator<D>& integrator);

 private:
  void flush_statistics();
  const Scene& scene_;
  std::filesystem::path out_dir_;
  std::filesystem::path statistics_path_;
  std::ofstream statistics_;
  bool has_restart_row_ = false;
};

}  // namespace sph
