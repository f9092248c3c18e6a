#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <numeric>
#include <random>
#include <string>

#include "sph/provenance.hpp"
#include "sph/snapshot.hpp"

namespace fs = std::filesystem;

namespace {

// A fresh folder per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() / ("sph_test_snapshot_" + std::to_string(::getpid()) + "_" +
                                         test->test_suite_name() + "_" + test->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  std::vector<fs::path> entries() const {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(path_)) out.push_back(e.path().filename());
    return out;
  }

 private:
  fs::path path_;
};

template <int D>
sph::Domain<D> make_domain() {
  sph::Domain<D> domain;
  for (int k = 0; k < D; ++k) {
    domain.lower[k] = 0.0;
    domain.upper[k] = 1.0 + 0.25 * k;
    domain.boundary[k] = k == 0 ? sph::Boundary::periodic : sph::Boundary::open;
  }
  return domain;
}

// Awkward values on purpose: random mantissas, -0.0, a subnormal, a NaN.
template <int D>
sph::Particles<D> make_particles(Eigen::Index n, const sph::Domain<D>& domain) {
  std::mt19937_64 rng(12345 + D);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  sph::Particles<D> p(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int k = 0; k < D; ++k) {
      p.position(k, i) = domain.lower[k] + unit(rng) * (domain.upper[k] - domain.lower[k]);
      p.velocity(k, i) = unit(rng) - 0.5;
    }
    p.internal_energy[i] = 1.0 + unit(rng);
    p.mass[i] = 1.0 / 3.0 + 1e-3 * unit(rng);
    p.smoothing_length[i] = 0.1 + 0.01 * unit(rng);
    p.density[i] = 0.5 + unit(rng);
    p.pressure[i] = 0.2 + unit(rng);
  }
  std::vector<std::int64_t> ids(static_cast<std::size_t>(n));
  std::iota(ids.begin(), ids.end(), 1000);
  std::shuffle(ids.begin(), ids.end(), rng);  // so that readers must sort by ID
  for (Eigen::Index i = 0; i < n; ++i) p.id[i] = ids[static_cast<std::size_t>(i)];
  if (n >= 3) {
    p.velocity(0, 0) = -0.0;
    p.internal_energy[1] = std::numeric_limits<double>::denorm_min();
    p.pressure[2] = std::numeric_limits<double>::quiet_NaN();
  }
  return p;
}

sph::SnapshotInfo make_info() {
  sph::SnapshotInfo info;
  info.time = 0.1 + 1e-17;
  info.step = 1234567890123;
  info.scene_name = "sod";
  info.scene_toml =
      "# Sod shock tube, ρ_L = 1\n[problem]\ngenerator = \"sod\"\n\n[kernel]\nname = "
      "\"cubic_spline\"\n";
  info.parameters = {{"problem.generator", "sod"},
                     {"kernel.name", "cubic_spline"},
                     {"time.end", "0.2"},
                     {"eos.gamma", "1.4"}};
  info.kernel_name = "cubic_spline";
  info.kernel_support = 2.0;
  info.eta = 1.2;
  info.gamma = 1.4;
  info.run_summary = {{"steps", 52.0}, {"wall_seconds", 0.125}, {"density_iterations", 3.0}};
  return info;
}

template <typename A>
void expect_bitwise_equal(const A& expected, const A& actual, const char* what) {
  ASSERT_EQ(expected.rows(), actual.rows()) << what;
  ASSERT_EQ(expected.cols(), actual.cols()) << what;
  const auto bytes = static_cast<std::size_t>(expected.size()) * sizeof(typename A::Scalar);
  if (bytes == 0) return;  // memcmp must not see the null data of empty arrays
  EXPECT_EQ(0, std::memcmp(expected.data(), actual.data(), bytes)) << what << " differs";
}

template <int D>
void check_round_trip(Eigen::Index n) {
  TempDir dir;
  const fs::path path = dir.path() / "snapshot_0001.h5";
  const auto domain = make_domain<D>();
  const auto particles = make_particles<D>(n, domain);
  const auto info = make_info();
  sph::write_snapshot(path, particles, domain, info);

  EXPECT_EQ(sph::snapshot_dimension(path), D);
  const sph::Snapshot<D> s = sph::read_snapshot<D>(path);
  const auto& p = s.particles;
  ASSERT_EQ(p.size(), n);
  expect_bitwise_equal(particles.position, p.position, "position");
  expect_bitwise_equal(particles.velocity, p.velocity, "velocity");
  expect_bitwise_equal(particles.internal_energy, p.internal_energy, "internal_energy");
  expect_bitwise_equal(particles.mass, p.mass, "mass");
  expect_bitwise_equal(particles.id, p.id, "id");
  expect_bitwise_equal(particles.smoothing_length, p.smoothing_length, "smoothing_length");
  expect_bitwise_equal(particles.density, p.density, "density");
  expect_bitwise_equal(particles.pressure, p.pressure, "pressure");

  expect_bitwise_equal(domain.lower, s.domain.lower, "domain.lower");
  expect_bitwise_equal(domain.upper, s.domain.upper, "domain.upper");
  EXPECT_EQ(domain.boundary, s.domain.boundary);

  EXPECT_EQ(std::memcmp(&info.time, &s.info.time, sizeof(double)), 0);
  EXPECT_EQ(s.info.step, info.step);
  EXPECT_EQ(s.info.scene_name, info.scene_name);
  EXPECT_EQ(s.info.scene_toml, info.scene_toml);
  EXPECT_EQ(s.info.parameters, info.parameters);
  EXPECT_EQ(s.info.kernel_name, info.kernel_name);
  EXPECT_EQ(s.info.kernel_support, info.kernel_support);
  EXPECT_EQ(s.info.eta, info.eta);
  EXPECT_EQ(s.info.gamma, info.gamma);
  EXPECT_EQ(s.info.run_summary, info.run_summary);
}

template <int D>
fs::path write_small(const fs::path& folder, Eigen::Index n = 10) {
  const fs::path path = folder / "snapshot_0000.h5";
  const auto domain = make_domain<D>();
  sph::write_snapshot(path, make_particles<D>(n, domain), domain, make_info());
  return path;
}

// Runs `body` and returns the runtime_error message it throws ("" if none).
template <typename F>
std::string error_of(F&& body) {
  try {
    body();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

// ---- HDF5 helpers for the layout checks

struct H5File {
  hid_t id;
  explicit H5File(const fs::path& path, unsigned flags = H5F_ACC_RDONLY)
      : id(H5Fopen(path.c_str(), flags, H5P_DEFAULT)) {}
  ~H5File() {
    if (id >= 0) H5Fclose(id);
  }
};

std::vector<double> read_doubles(hid_t file, const char* object, const char* attribute) {
  const hid_t a = H5Aopen_by_name(file, object, attribute, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t space = H5Aget_space(a);
  std::vector<double> out(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
  H5Aread(a, H5T_NATIVE_DOUBLE, out.data());
  H5Sclose(space);
  H5Aclose(a);
  return out;
}

std::string read_fixed_string(hid_t file, const char* object, const char* attribute,
                              bool* variable) {
  const hid_t a = H5Aopen_by_name(file, object, attribute, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t type = H5Aget_type(a);
  *variable = H5Tis_variable_str(type) > 0;
  std::string value;
  if (H5Tget_class(type) == H5T_STRING && !*variable) {
    value.resize(H5Tget_size(type));
    H5Aread(a, type, value.data());
    value.resize(std::min(value.size(), value.find('\0')));
  }
  H5Tclose(type);
  H5Aclose(a);
  return value;
}

}  // namespace

// ---------------------------------------------------------------- round trips

TEST(SnapshotRoundTrip, OneDimensionalIsBitwise) {
  check_round_trip<1>(17);
}
TEST(SnapshotRoundTrip, TwoDimensionalIsBitwise) {
  check_round_trip<2>(23);
}
TEST(SnapshotRoundTrip, ThreeDimensionalIsBitwise) {
  check_round_trip<3>(31);
}
TEST(SnapshotRoundTrip, EmptyParticleSetRoundTrips) {
  check_round_trip<3>(0);
}

TEST(SnapshotRoundTrip, LargeSceneTextSurvives) {
  // Beyond the 64 KiB a compact HDF5 attribute may hold.
  TempDir dir;
  const fs::path path = dir.path() / "big.h5";
  auto info = make_info();
  info.scene_toml.clear();
  for (int i = 0; info.scene_toml.size() < 300000; ++i)
    info.scene_toml += "key_" + std::to_string(i) + " = " + std::to_string(i) + "  # comment\n";
  const auto domain = make_domain<1>();
  sph::write_snapshot(path, make_particles<1>(4, domain), domain, info);
  EXPECT_EQ(sph::read_snapshot<1>(path).info.scene_toml, info.scene_toml);
}

// ---------------------------------------------------------------- atomic writing

TEST(SnapshotWrite, LeavesOnlyTheFinalFile) {
  TempDir dir;
  const fs::path path = write_small<3>(dir.path());
  EXPECT_TRUE(fs::is_regular_file(path));
  EXPECT_FALSE(fs::exists(sph::snapshot_temporary_path(path)));
  auto entries = dir.entries();
  std::sort(entries.begin(), entries.end());
  EXPECT_EQ(entries, (std::vector<fs::path>{"snapshot_0000.h5", "snapshot_0000.xmf"}));
  EXPECT_EQ(sph::snapshot_temporary_path(path).filename().string(),
            ".snapshot_0000.h5.tmp-" + std::to_string(::getpid()));
}

TEST(SnapshotWrite, ReplacesAnExistingFile) {
  TempDir dir;
  const fs::path path = write_small<2>(dir.path());
  auto info = make_info();
  info.time = 2.5;
  const auto domain = make_domain<2>();
  sph::write_snapshot(path, make_particles<2>(5, domain), domain, info);
  const auto s = sph::read_snapshot<2>(path);
  EXPECT_EQ(s.info.time, 2.5);
  EXPECT_EQ(s.particles.size(), 5);
  EXPECT_EQ(dir.entries().size(), 2u);  // the snapshot and its .xmf
}

TEST(SnapshotWrite, MissingFolderThrowsAndLeavesNothing) {
  TempDir dir;
  const fs::path path = dir.path() / "missing" / "snapshot_0000.h5";
  const auto domain = make_domain<3>();
  const std::string message = error_of(
      [&] { sph::write_snapshot(path, make_particles<3>(4, domain), domain, make_info()); });
  EXPECT_NE(message.find(path.string()), std::string::npos) << message;
  EXPECT_NE(message.find("does not exist"), std::string::npos) << message;
  EXPECT_TRUE(dir.entries().empty());
}

TEST(SnapshotWrite, InconsistentParticleArraysThrowAndLeaveNothing) {
  TempDir dir;
  const fs::path path = dir.path() / "snapshot_0000.h5";
  const auto domain = make_domain<2>();
  auto particles = make_particles<2>(6, domain);
  particles.density.resize(5);
  const std::string message =
      error_of([&] { sph::write_snapshot(path, particles, domain, make_info()); });
  EXPECT_NE(message.find("Densities"), std::string::npos) << message;
  EXPECT_TRUE(dir.entries().empty());
}

TEST(SnapshotWrite, FailureDuringWritingRemovesTheTemporary) {
  // A duplicate attribute name makes HDF5 fail after the file was created.
  TempDir dir;
  const fs::path path = dir.path() / "snapshot_0000.h5";
  auto info = make_info();
  info.parameters.push_back(info.parameters.front());
  const auto domain = make_domain<1>();
  const std::string message =
      error_of([&] { sph::write_snapshot(path, make_particles<1>(4, domain), domain, info); });
  EXPECT_NE(message.find("Parameters/problem.generator"), std::string::npos) << message;
  EXPECT_TRUE(dir.entries().empty());
}

TEST(SnapshotWrite, FailedRenameRemovesTheTemporary) {
  // A non-empty folder under the final name cannot be replaced by a file.
  TempDir dir;
  const fs::path path = dir.path() / "snapshot_0000.h5";
  fs::create_directories(path / "occupied");
  const auto domain = make_domain<2>();
  const std::string message = error_of(
      [&] { sph::write_snapshot(path, make_particles<2>(4, domain), domain, make_info()); });
  EXPECT_NE(message.find("cannot rename"), std::string::npos) << message;
  EXPECT_EQ(dir.entries(), std::vector<fs::path>{"snapshot_0000.h5"});
  EXPECT_TRUE(fs::is_directory(path));
}

// Issue 14, defect 1: a full disk crashed the process at exit (SIGSEGV in
// H5F__close_cb) because a file whose close had failed stayed open. A file
// size limit (RLIMIT_FSIZE, with SIGXFSZ ignored so write() fails with
// EFBIG) stands in for the full disk; it needs no root and no tmpfs. The
// child process must then exit normally through HDF5's exit handlers.
TEST(SnapshotWrite, FullDiskDefect1FailsCleanlyAndKeepsEarlierSnapshots) {
  TempDir dir;
  const fs::path earlier = write_small<3>(dir.path());
  const fs::path later = dir.path() / "snapshot_0001.h5";
  const auto domain = make_domain<3>();
  const auto particles = make_particles<3>(2000, domain);
  const fs::path message_file = dir.path() / "message.txt";
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{16384, 16384};
    if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) std::_Exit(10);
    int code = 11;
    try {
      sph::write_snapshot(later, particles, domain, make_info());
    } catch (const std::runtime_error& e) {
      std::ofstream(message_file) << e.what();
      code = 0;
    }
    std::exit(code);  // runs HDF5's atexit handlers, where the crash was
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status)) << "the writer died of signal " << WTERMSIG(status);
  ASSERT_EQ(WEXITSTATUS(status), 0) << "10: setrlimit failed, 11: the write did not throw";
  std::ifstream in(message_file);
  const std::string message((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  fs::remove(message_file);
  EXPECT_NE(message.find(later.string()), std::string::npos) << message;
  EXPECT_NE(message.find(std::strerror(EFBIG)), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << "one line: " << message;
  auto left = dir.entries();
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<fs::path>{"snapshot_0000.h5", "snapshot_0000.xmf"}));
  EXPECT_EQ(sph::read_snapshot<3>(earlier).particles.size(), 10);
}

// ---------------------------------------------------------------- read errors

TEST(SnapshotRead, MissingFileThrowsNamingThePath) {
  TempDir dir;
  const fs::path path = dir.path() / "nowhere.h5";
  const std::string message = error_of([&] { sph::read_snapshot<3>(path); });
  EXPECT_NE(message.find(path.string()), std::string::npos) << message;
  EXPECT_NE(message.find("does not exist"), std::string::npos) << message;
  EXPECT_NE(error_of([&] { sph::snapshot_dimension(path); }).find(path.string()),
            std::string::npos);
}

TEST(SnapshotRead, NonHdf5FileThrowsNamingThePath) {
  TempDir dir;
  const fs::path path = dir.path() / "notes.h5";
  std::ofstream(path) << "this is not HDF5\n";
  const std::string message = error_of([&] { sph::read_snapshot<1>(path); });
  EXPECT_NE(message.find(path.string()), std::string::npos) << message;
  EXPECT_NE(message.find("not an HDF5 file"), std::string::npos) << message;
}

TEST(SnapshotRead, MissingDensitiesThrowsNamingTheDataset) {
  TempDir dir;
  const fs::path path = write_small<3>(dir.path());
  {
    H5File file(path, H5F_ACC_RDWR);
    ASSERT_GE(file.id, 0);
    ASSERT_GE(H5Ldelete(file.id, "PartType0/Densities", H5P_DEFAULT), 0);
  }
  const std::string message = error_of([&] { sph::read_snapshot<3>(path); });
  EXPECT_NE(message.find(path.string()), std::string::npos) << message;
  EXPECT_NE(message.find("missing dataset PartType0/Densities"), std::string::npos) << message;
}

TEST(SnapshotRead, DimensionMismatchThrows) {
  TempDir dir;
  const fs::path path = write_small<2>(dir.path());
  EXPECT_EQ(sph::snapshot_dimension(path), 2);
  const std::string message = error_of([&] { sph::read_snapshot<3>(path); });
  EXPECT_NE(message.find(path.string()), std::string::npos) << message;
  EXPECT_NE(message.find("dimension mismatch"), std::string::npos) << message;
}

// ---------------------------------------------------------------- layout

TEST(SnapshotLayout, CodeIsTheFixedLengthStringSwift) {
  TempDir dir;
  const fs::path path = write_small<3>(dir.path());
  H5File file(path);
  ASSERT_GE(file.id, 0);
  bool variable = true;
  EXPECT_EQ(read_fixed_string(file.id, "Header", "Code", &variable), "SWIFT");
  EXPECT_FALSE(variable) << "yt 4.1 crashes on a variable-length Header/Code";
}

TEST(SnapshotLayout, AllGroupsReadersOpenExist) {
  TempDir dir;
  const fs::path path = write_small<3>(dir.path());
  H5File file(path);
  ASSERT_GE(file.id, 0);
  for (const char* group : {"Header", "Units", "RuntimePars", "Policy", "Parameters", "HydroScheme",
                            "SubgridScheme", "RunSummary", "PartType0"}) {
    H5O_info_t info;
    ASSERT_GE(H5Oget_info_by_name(file.id, group, &info, H5P_DEFAULT), 0) << group;
    EXPECT_EQ(info.type, H5O_TYPE_GROUP) << group;
  }
  EXPECT_GT(H5Aexists_by_name(file.id, "RuntimePars", "PeriodicBoundariesOn", H5P_DEFAULT), 0);
  EXPECT_GT(H5Aexists_by_name(file.id, "Policy", "cosmological integration", H5P_DEFAULT), 0);
  EXPECT_GT(H5Aexists_by_name(file.id, "Parameters", "scene_toml", H5P_DEFAULT), 0);
}

TEST(SnapshotLayout, SingularNamesAreSoftLinksThatResolve) {
  TempDir dir;
  const fs::path path = write_small<3>(dir.path());
  H5File file(path);
  ASSERT_GE(file.id, 0);
  const std::vector<std::pair<const char*, const char*>> links{
      {"PartType0/Density", "PartType0/Densities"},
      {"PartType0/InternalEnergy", "PartType0/InternalEnergies"},
      {"PartType0/Pressure", "PartType0/Pressures"}};
  for (const auto& [link, target] : links) {
    H5L_info_t info;
    ASSERT_GE(H5Lget_info(file.id, link, &info, H5P_DEFAULT), 0) << link;
    EXPECT_EQ(info.type, H5L_TYPE_SOFT) << link;
    EXPECT_GT(H5Oexists_by_name(file.id, link, H5P_DEFAULT), 0) << link << " dangles";
    std::vector<double> via_link(10), direct(10);
    const hid_t a = H5Dopen2(file.id, link, H5P_DEFAULT);
    const hid_t b = H5Dopen2(file.id, target, H5P_DEFAULT);
    ASSERT_GE(a, 0);
    ASSERT_GE(b, 0);
    H5Dread(a, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, via_link.data());
    H5Dread(b, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, direct.data());
    H5Dclose(a);
    H5Dclose(b);
    EXPECT_EQ(0, std::memcmp(via_link.data(), direct.data(), 10 * sizeof(double))) << link;
  }
}

TEST(SnapshotLayout, HeaderPadsUnusedAxesAndStatesTheConvention) {
  TempDir dir;
  const fs::path path = write_small<2>(dir.path(), 7);
  H5File file(path);
  ASSERT_GE(file.id, 0);
  EXPECT_EQ(read_doubles(file.id, "Header", "BoxSize"), (std::vector<double>{1.0, 1.25, 1.0}));
  EXPECT_EQ(read_doubles(file.id, "Header", "NumPart_ThisFile"),
            (std::vector<double>{7, 0, 0, 0, 0, 0}));
  EXPECT_EQ(read_doubles(file.id, "Header", "Dimension"), std::vector<double>{2});
  EXPECT_EQ(read_doubles(file.id, "RuntimePars", "PeriodicBoundariesOn"), std::vector<double>{1});
  bool variable = true;
  const std::string convention =
      read_fixed_string(file.id, "HydroScheme", "Smoothing length convention", &variable);
  EXPECT_NE(convention.find("CodeSmoothingLengths"), std::string::npos) << convention;
  EXPECT_NE(convention.find("H = 2"), std::string::npos) << convention;
  // Coordinates are N x 3 with the unused axis zero.
  const hid_t d = H5Dopen2(file.id, "PartType0/Coordinates", H5P_DEFAULT);
  ASSERT_GE(d, 0);
  std::vector<double> xyz(21, -1.0);
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, xyz.data());
  H5Dclose(d);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(xyz[3 * i + 2], 0.0);
}

TEST(SnapshotLayout, EachReaderGetsTheSmoothingLengthItAssumes) {
  TempDir dir;
  const fs::path path = dir.path() / "snapshot_0000.h5";
  const auto domain = make_domain<3>();
  const auto particles = make_particles<3>(9, domain);
  auto info = make_info();
  info.kernel_support = 2.5;
  info.kernel_standard_deviation = 0.619139;
  sph::write_snapshot(path, particles, domain, info);
  H5File file(path);
  ASSERT_GE(file.id, 0);
  const auto read = [&](const char* name) {
    std::vector<double> out(9, -1.0);
    const hid_t d = H5Dopen2(file.id, name, H5P_DEFAULT);
    EXPECT_GE(d, 0) << name;
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
    H5Dclose(d);
    return out;
  };
  const auto own = read("PartType0/CodeSmoothingLengths");
  const auto support = read("PartType0/SmoothingLength");
  const auto swift = read("PartType0/SmoothingLengths");
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(own[i], particles.smoothing_length[i]);
    EXPECT_EQ(support[i], 2.5 * particles.smoothing_length[i]);
    EXPECT_EQ(swift[i], 2.0 * 0.619139 * particles.smoothing_length[i]);
  }
  EXPECT_EQ(read_doubles(file.id, "HydroScheme", "Kernel gamma"),
            std::vector<double>{2.5 / (2.0 * 0.619139)});
  EXPECT_EQ(read_doubles(file.id, "HydroScheme", "Kernel support factor H"),
            std::vector<double>{2.5});
}

TEST(SnapshotLayout, ProvenanceIsInTheCodeGroup) {
  TempDir dir;
  const fs::path path = write_small<1>(dir.path());
  H5File file(path);
  ASSERT_GE(file.id, 0);
  bool variable = true;
  for (const auto& [key, value] : sph::provenance().entries())
    EXPECT_EQ(read_fixed_string(file.id, "Code", key.c_str(), &variable), value) << key;
  EXPECT_EQ(read_fixed_string(file.id, "Code", "Git Revision", &variable),
            sph::provenance().git_revision);
  EXPECT_FALSE(sph::provenance().git_revision.empty());
}

TEST(SnapshotRead, EarlierLayoutWithOurHInSmoothingLengthsStillReads) {
  // Before each reader had its own smoothing length, SmoothingLengths held
  // this code's h and HydroScheme "Kernel eta" our eta: turn a snapshot into
  // that layout and read it back.
  TempDir dir;
  const fs::path path = dir.path() / "snapshot_0003.h5";
  const auto domain = make_domain<2>();
  const auto particles = make_particles<2>(8, domain);
  auto info = make_info();
  info.kernel_standard_deviation = 0.562429;  // SWIFT's h and eta differ from ours by 1.12
  sph::write_snapshot(path, particles, domain, info);
  {
    H5File file(path, H5F_ACC_RDWR);
    ASSERT_GE(file.id, 0);
    ASSERT_GE(H5Ldelete(file.id, "PartType0/CodeSmoothingLengths", H5P_DEFAULT), 0);
    ASSERT_GE(H5Adelete_by_name(file.id, "HydroScheme", "Code kernel eta", H5P_DEFAULT), 0);
    const hid_t d = H5Dopen2(file.id, "PartType0/SmoothingLengths", H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT,
             particles.smoothing_length.data());
    H5Dclose(d);
    // Recreated, not rewritten: HDF5 1.10 cannot find an attribute to write
    // in dense storage after another was deleted ("can't locate open attribute").
    ASSERT_GE(H5Adelete_by_name(file.id, "HydroScheme", "Kernel eta", H5P_DEFAULT), 0);
    const double eta = 1.2;
    const hid_t space = H5Screate(H5S_SCALAR);  // the earlier layout's scalars
    const hid_t a = H5Acreate_by_name(file.id, "HydroScheme", "Kernel eta", H5T_IEEE_F64LE, space,
                                      H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(a, 0);
    EXPECT_GE(H5Awrite(a, H5T_NATIVE_DOUBLE, &eta), 0);
    H5Aclose(a);
    H5Sclose(space);
  }
  const auto s = sph::read_snapshot<2>(path);
  expect_bitwise_equal(particles.smoothing_length, s.particles.smoothing_length,
                       "smoothing_length");
  EXPECT_EQ(s.info.eta, 1.2);
}
