// Snapshots: the particle state, the box and the run's provenance in one HDF5
// file, laid out as a SWIFT snapshot so that existing readers (yt, swiftsimio,
// h5py scripts) open it. This module owns that layout, the atomic write
// (temporary file, then rename) and the exact read-back used for restarts.
//
// Layout (see shared/FIELD-NOTES.md for what yt 4.1 needs):
//   Header        BoxSize, BoxLower, BoxUpper (double[3]), Boundary (int[3],
//                 0 periodic / 1 open), Dimension, Time, Step, NumPart_*,
//                 MassTable, NumFilesPerSnapshot, Code = "SWIFT", Scene, ...
//   Units         the five base units (all 1), nothing else (swiftsimio)
//   Code          provenance (provenance.hpp), with SWIFT's names where it has them
//   RuntimePars, Policy, HydroScheme, SubgridScheme, Parameters, RunSummary
//   PartType0     one dataset per field of the field table in snapshot.cpp;
//                 vectors are N×3, zero-padded in 1D and 2D. SWIFT's current
//                 (plural) names are the datasets; yt 4.1's singular names
//                 are soft links to them. Each dataset carries SWIFT's unit
//                 attributes (U_L exponent, ..., conversion factors).
// Numbers in attributes are 1-element arrays, as SWIFT writes them and
// swiftsimio reads them (value[0]).
// Smoothing lengths, one per reader's assumption (read from yt 4.1's and
// swiftsimio 8's code): CodeSmoothingLengths is our h (support H·h), exact,
// the one read back; SmoothingLengths is SWIFT's h = 2σ (σ the kernel's
// standard deviation per axis; support γ·h), which swiftsimio scales by its
// own γ; SmoothingLength is the support radius H·h, which yt 4.1 uses as the
// radius of its kernels. HydroScheme states H, σ/h and γ.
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
  double kernel_support = 2;               // H: the kernel vanishes beyond H·h
  double kernel_standard_deviation = 0.5;  // sigma / h per axis; SWIFT's h is 2 sigma
  double eta = 1.2;
  double gamma = 5.0 / 3.0;
  // density.formulation = "pressure_energy": HydroScheme says so and the
  // Pressures dataset holds the kernel sum P-bar.
  bool pressure_energy = false;
  // E.g. integrator counters and wall time, in the order given.
  std::vector<std::pair<std::string, double>> run_summary;
};

// Writes atomically: the file is built in memory, written and synced to
// ".<name>.tmp-<pid>" in the same folder, then renamed to `path` (replacing an
// existing file). On failure (a full disk, say) the temporary is removed,
// nothing appears under `path`, and no HDF5 handle stays open. Then writes
// its XDMF description beside it (write_snapshot_xdmf).
template <int D>
void write_snapshot(const std::filesystem::path& path, const Particles<D>& p,
                    const Domain<D>& domain, const SnapshotInfo& info);

// The same file written by every rank of a distributed run at once
// (parallel HDF5, MPI-IO), to `temporary`: each rank passes its run of the
// particles in ID order, starting at place `offset` of `total`. Collective;
// the MPI build only. Then rank 0 publishes it: renames it to `path` and
// writes the XDMF beside it (removing the temporary if the rename fails).
template <int D>
void write_snapshot_collective(const std::filesystem::path& temporary, const Particles<D>& slice,
                               std::int64_t offset, std::int64_t total, const Domain<D>& domain,
                               const SnapshotInfo& info);
void publish_collective_snapshot(const std::filesystem::path& temporary,
                                 const std::filesystem::path& path);

// XDMF (for ParaView and VisIt, which read these files only through one):
// a Polyvertex grid of NumPart_ThisFile[0] points, XYZ geometry from
// Coordinates, and every other PartType0 dataset (not the soft links) as a
// node attribute. Written from what the HDF5 file holds, so every reference
// names a dataset that exists, with its shape; references are relative paths.
// "snapshot_0001.h5" -> "snapshot_0001.xmf".
std::filesystem::path snapshot_xdmf_path(const std::filesystem::path& snapshot);
void write_snapshot_xdmf(const std::filesystem::path& snapshot);
// A temporal collection of the given snapshots, in the order given.
void write_xdmf_series(const std::filesystem::path& series,
                       const std::vector<std::filesystem::path>& snapshots);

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

// Initial conditions from a SWIFT/GADGET-style HDF5 file (the "file"
// problem generator). Needs Header/Dimension (= D) and Header/BoxSize (one
// number or one per axis; the box is [BoxLower or 0, + BoxSize)), and
// PartType0 Coordinates and Velocities (N x 3 or N x D), Masses and
// InternalEnergy (or InternalEnergies), N values each; reads SmoothingLength
// (SWIFT's h, divided by swift_h_per_h = 2 sigma / h to give ours) and
// ParticleIDs if present, and CodeSmoothingLengths (ours, exact) in
// preference, so that a snapshot of this code is an IC file too. Any type
// HDF5 converts to double (or to int64 for IDs) is accepted. Every value is
// checked: finite, masses and energies positive, positions inside the box,
// IDs unique; a fault throws ConfigError naming the file, the dataset and
// the row. Time and the other fields are ignored.
template <int D>
struct InitialConditions {
  Particles<D> particles;  // ids 0..N-1 when the file has none
  Vec<D> lower, upper;
  bool has_smoothing_length = false;  // else smoothing_length is unset
};
template <int D>
InitialConditions<D> read_initial_conditions(const std::filesystem::path& path,
                                             double swift_h_per_h);

// The rows of PartType0/Coordinates in an initial-conditions file, read
// without reading the particles (budget.hpp refuses a file too large before
// it is loaded); 0 when the file cannot be read, which
// read_initial_conditions then reports with the reason.
std::int64_t initial_conditions_particle_count(const std::filesystem::path& path);

// The temporary name write_snapshot uses for `path` in this process.
std::filesystem::path snapshot_temporary_path(const std::filesystem::path& path);

}  // namespace sph
