// Provenance: what built and ran this program, so that every output file says
// where it came from. This module owns the version, the git revision of the
// source tree at build time ("unknown" outside a git checkout), the compiler
// and its flags, the OpenMP thread count, the MPI ranks and library, the host
// and the start time of the process. `sph --version`, every snapshot (group Code) and summary.json
// show the same entries, in the same order.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace sph {

struct Provenance {
  std::string version;           // project version, e.g. "0.1.0"
  std::string git_revision;      // `git describe --always --dirty`, or "unknown"
  std::string compiler;          // e.g. "GNU 12.2.0"
  std::string compiler_flags;    // the flags every source was compiled with
  std::string build_type;        // CMake build type
  std::string hdf5_version;      // of the library linked
  int threads = 1;               // omp_get_max_threads() at the start
  int ranks = 1;                 // MPI ranks of the run (1 without mpirun)
  std::string mpi_library;       // the MPI library's name and version, or "none"
  std::string host;              // gethostname()
  std::string start_time;        // UTC, ISO 8601, e.g. "2026-12-15T21:03:07Z"
  std::string start_time_swift;  // the same in SWIFT's "%H:%M:%S %Y-%m-%d %Z"

  // Name/value pairs in display order, names as written to files.
  std::vector<std::pair<std::string, std::string>> entries() const;
};

// Captured once, on the first call (the start of the run).
const Provenance& provenance();

}  // namespace sph
