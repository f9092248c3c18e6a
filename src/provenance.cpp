#include "sph/provenance.hpp"

#include <hdf5.h>
#include <omp.h>
#include <unistd.h>

#include <array>
#include <ctime>

#include "sph/parallel/communicator.hpp"

namespace sph {

namespace build {
extern const char* const kGitRevision;  // generated at build time (cmake/git_revision.cmake)
}

namespace {

std::string utc_time(std::time_t t, const char* format) {
  std::tm parts{};
  gmtime_r(&t, &parts);
  std::array<char, 64> text{};
  const std::size_t n = std::strftime(text.data(), text.size(), format, &parts);
  return std::string(text.data(), n);
}

std::string host_name() {
  std::array<char, 256> name{};
  if (::gethostname(name.data(), name.size() - 1) != 0 || name[0] == '\0') return "unknown";
  return name.data();
}

std::string compiler_name() {
#if defined(__clang__)
  return std::string("Clang ") + __clang_version__;
#elif defined(__GNUC__)
  return std::string("GNU ") + __VERSION__;
#else
  return "unknown";
#endif
}

std::string hdf5_version() {
  unsigned major = 0, minor = 0, release = 0;
  if (H5get_libversion(&major, &minor, &release) < 0) return "unknown";
  return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(release);
}

Provenance capture() {
  Provenance p;
  p.version = SPH_VERSION;
  p.git_revision = build::kGitRevision;
  p.compiler = compiler_name();
  p.compiler_flags = SPH_CXX_FLAGS;
  p.build_type = SPH_BUILD_TYPE;
  p.hdf5_version = hdf5_version();
  p.threads = omp_get_max_threads();
  p.ranks = Communicator::world().size();
  p.mpi_library = Communicator::library();
  p.host = host_name();
  const std::time_t now = std::time(nullptr);
  p.start_time = utc_time(now, "%Y-%m-%dT%H:%M:%SZ");
  p.start_time_swift = utc_time(now, "%H:%M:%S %Y-%m-%d UTC");
  return p;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> Provenance::entries() const {
  return {{"version", version},
          {"git_revision", git_revision},
          {"compiler", compiler},
          {"compiler_flags", compiler_flags},
          {"build_type", build_type},
          {"hdf5_version", hdf5_version},
          {"threads", std::to_string(threads)},
          {"ranks", std::to_string(ranks)},
          {"mpi_library", mpi_library},
          {"host", host},
          {"start_time", start_time}};
}

const Provenance& provenance() {
  static const Provenance p = capture();
  return p;
}

}  // namespace sph
