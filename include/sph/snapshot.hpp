// Snapshots: the particle state, the box and the run's provenance in one HDF5
// file, laid out as a SWIFT snapshot so that existing readers (yt, swiftsimio,
// h5py scripts) open it. This module owns that layout, the atomic write
// (temporary file, then rename) and the exact read-back used for restarts.
//
// Layout (see shared/FIELD-NOTES.md for what yt 4.1 needs):
//   Header        BoxSize, BoxLower, BoxUpper (double[3]), Boundary (int[3],
//                 0 periodic / 1 open), Dimension, Time, Step, NumPart_*,
//                 MassTable, NumFilesPerSnapshot, Code = "SWIFT", Scene
//   Units, RuntimePars, Policy, HydroScheme, SubgridScheme, Parameters, RunSummary
//   PartType0     one dataset per field of the field table in snapshot.cpp;
//                 vectors are N×3, zero-padded in 1D and 2D. SWIFT's current
//                 (plural) names are the datasets; yt 4.1's singular names
//                 are soft links to them.
// SmoothingLengths holds our h (support radius H·h), not SWIFT's h or
// GADGET's H; HydroScheme states H so a reader can convert.
// Strings are fixed-length UTF-8: yt 4.1 crashes on a variable-length Code.
// Every error throws std::runtime_error naming the file and what is wrong.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "sph/domain.hpp"
#include "sph/particles.hpp"

namespace sph {

struct SnapshotInfo {
  double time = 0;
  std::int64_t step = 0;
  std::string scene_name;  // e.g. "sod"
  std::string scene_toml;  // the whole resolved scene, for restart and provenance
  // Flattened resolved scene, "table.key" -> value text, in scene order.
  std::vector<std::pair<std::string, std::string>> parameters;
  std::string kernel_name;
  double kernel_support = 2;  // H: the kernel vanishes beyond H·h
  double eta = 1.2;
  double gamma = 5.0 / 3.0;
  // E.g. integrator counters and wall time, in the order given.
  std::vector<std::pair<std::string, double>> run_summary;
};

// Writes atomically: to ".<name>.tmp-<pid>" in the same folder, then renames
// to `path` (replacing an existing file). On failure the temporary is removed
// and nothing appears under `path`.
template <int D>
void write_snapshot(const std::filesystem::path& path, const Particles<D>& p,
                    const Domain<D>& domain, const SnapshotInfo& info);

template <int D>
struct Snapshot {
  Particles<D> particles;  // stored fields exact; fields not stored keep Particles' defaults
  Domain<D> domain;
  SnapshotInfo info;
};

// Header/Dimension of a snapshot, to choose the read_snapshot<D> to call.
int snapshot_dimension(const std::filesystem::path& path);

// Reproduces what write_snapshot<D> stored bit for bit. Throws if the file's
// Dimension is not D.
template <int D>
Snapshot<D> read_snapshot(const std::filesystem::path& path);

// The temporary name write_snapshot uses for `path` in this process.
std::filesystem::path snapshot_temporary_path(const std::filesystem::path& path);

}  // namespace sph
