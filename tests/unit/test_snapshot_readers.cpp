// Snapshots as other programs read them: yt (through tools/sph_yt.py),
// swiftsimio's way of reading the metadata, and XDMF for ParaView. Each test
// writes a snapshot with write_snapshot and runs a check in tests/python/; a
// check whose Python modules are missing skips with the reason.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "../support/python.hpp"
#include "../support/scene_runner.hpp"
#include "sph/kernel.hpp"
#include "sph/problems.hpp"
#include "sph/snapshot.hpp"

namespace fs = std::filesystem;
using sph::testing_support::run_python_check;
using sph::testing_support::shell_quote;

namespace {

// A fresh folder per test, removed afterwards.
class Folder : public sph::testing_support::TempFolder {
 public:
  Folder()
      : TempFolder("readers_" + std::to_string(::getpid()) + "_" +
                   ::testing::UnitTest::GetInstance()->current_test_info()->name()) {
    fs::create_directories(path());
  }
};

// A uniform lattice of unit density filling the periodic unit box, with the
// lattice h = eta / per_axis of the given kernel; IDs in reverse order so
// that readers must sort by them.
template <int D>
fs::path write_lattice(const fs::path& path, const std::string& kernel_name, int per_axis,
                       double time = 0.0) {
  sph::Domain<D> domain;
  domain.lower.setZero();
  domain.upper.setOnes();
  const Eigen::Matrix<int, D, 1> counts = Eigen::Matrix<int, D, 1>::Constant(per_axis);
  const sph::VecArray<D> x = sph::regular_lattice<D>(domain.lower, domain.upper, counts);
  sph::Particles<D> p(x.cols());
  p.position = x;
  p.velocity.setZero();
  p.mass.setConstant(1.0 / static_cast<double>(p.size()));
  p.density.setOnes();
  p.internal_energy.setConstant(1.5);
  p.pressure.setOnes();
  p.smoothing_length.setConstant(1.2 / per_axis);
  for (Eigen::Index i = 0; i < p.size(); ++i) p.id[i] = p.size() - i;
  const sph::Kernel kernel = sph::Kernel::from_name(kernel_name, D);
  sph::SnapshotInfo info;
  info.time = time;
  info.scene_name = "lattice";
  info.kernel_name = kernel_name;
  info.kernel_support = kernel.support();
  info.kernel_standard_deviation = kernel.standard_deviation();
  sph::write_snapshot(path, p, domain, info);
  return path;
}

template <int D>
void check_yt_loads(int per_axis) {
  Folder folder;
  const fs::path path =
      write_lattice<D>(folder.path() / "snapshot_0000.h5", "cubic_spline", per_axis);
  SPH_EXPECT_PYTHON_CHECK_PASSES(run_python_check("check_yt.py", shell_quote(path.string())));
}

// SWIFT defines these kernels in these dimensions (src/kernel_hydro.h); the
// check compares our gamma with SWIFT's for each.
template <int D>
void check_swiftsimio_metadata(const std::vector<std::string>& kernels) {
  Folder folder;
  for (const std::string& kernel : kernels) {
    const fs::path path = write_lattice<D>(folder.path() / (kernel + ".h5"), kernel, 8);
    const auto r = run_python_check("check_swiftsimio_metadata.py", shell_quote(path.string()));
    if (r.status == 77) GTEST_SKIP() << r.output;
    EXPECT_EQ(r.status, 0) << kernel << " " << D << "D: " << r.output;
  }
}

}  // namespace

// ---------------------------------------------------------------- yt

TEST(SnapshotYt, LoadsOneDimensionalThroughSphYt) {
  check_yt_loads<1>(64);
}
TEST(SnapshotYt, LoadsTwoDimensionalThroughSphYt) {
  check_yt_loads<2>(12);
}
TEST(SnapshotYt, LoadsThreeDimensionalThroughSphYt) {
  check_yt_loads<3>(6);
}

// The measure: stored h (support 2h) gave a grid of dots with a 50%
// spread; the support radius in SmoothingLength must give a flat column.
TEST(SnapshotYt, ProjectionOfAUniformLatticeIsFlatToOnePercent) {
  Folder folder;
  const fs::path path = write_lattice<3>(folder.path() / "snapshot_0000.h5", "cubic_spline", 16);
  SPH_EXPECT_PYTHON_CHECK_PASSES(
      run_python_check("check_yt_projection.py", shell_quote(path.string()) + " 0.01"));
}

// ---------------------------------------------------------------- swiftsimio

TEST(SnapshotSwiftsimio, OneDimensionalMetadataReadsAsSwiftsimioReadsIt) {
  check_swiftsimio_metadata<1>({"cubic_spline", "quartic_spline", "quintic_spline"});
}
TEST(SnapshotSwiftsimio, TwoDimensionalMetadataReadsAsSwiftsimioReadsIt) {
  check_swiftsimio_metadata<2>(sph::Kernel::names());
}
TEST(SnapshotSwiftsimio, ThreeDimensionalMetadataReadsAsSwiftsimioReadsIt) {
  check_swiftsimio_metadata<3>(sph::Kernel::names());
}

// ---------------------------------------------------------------- XDMF

TEST(SnapshotXdmf, EachSnapshotAndTheSeriesPointAtRealDatasets) {
  Folder folder;
  std::vector<fs::path> snapshots;
  for (int k = 0; k < 3; ++k)
    snapshots.push_back(
        write_lattice<2>(folder.path() / ("snapshot_000" + std::to_string(k) + ".h5"),
                         "cubic_spline", 6 + k, 0.5 * k));
  const fs::path series = folder.path() / "snapshots.xmf";
  sph::write_xdmf_series(series, snapshots);
  std::string arguments = shell_quote(series.string());
  for (const fs::path& s : snapshots) {
    EXPECT_TRUE(fs::is_regular_file(sph::snapshot_xdmf_path(s))) << s;
    arguments += ' ';
    arguments += shell_quote(sph::snapshot_xdmf_path(s).string());
  }
  SPH_EXPECT_PYTHON_CHECK_PASSES(run_python_check("check_xdmf.py", arguments));
}

TEST(SnapshotXdmf, CheckFindsAReferenceToAMissingDataset) {
  // The check itself must be able to fail: remove a dataset the XMF names.
  Folder folder;
  const fs::path path = write_lattice<1>(folder.path() / "snapshot_0000.h5", "cubic_spline", 16);
  const auto removed = sph::testing_support::run_command(
      sph::testing_support::python() + " -c " +
      shell_quote("import h5py, sys; f = h5py.File(sys.argv[1], 'r+'); del f['PartType0/Masses']") +
      " " + shell_quote(path.string()));
  if (removed.status != 0) GTEST_SKIP() << "cannot edit the file with h5py: " << removed.output;
  const auto r =
      run_python_check("check_xdmf.py", shell_quote(sph::snapshot_xdmf_path(path).string()));
  if (r.status == 77) GTEST_SKIP() << r.output;
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("PartType0/Masses"), std::string::npos) << r.output;
}

TEST(SnapshotXdmf, ParaViewReadsEveryParticle) {
  Folder folder;
  std::vector<fs::path> snapshots{
      write_lattice<3>(folder.path() / "snapshot_0000.h5", "cubic_spline", 5, 0.0),
      write_lattice<3>(folder.path() / "snapshot_0001.h5", "cubic_spline", 5, 0.1)};
  const fs::path series = folder.path() / "snapshots.xmf";
  sph::write_xdmf_series(series, snapshots);
  SPH_EXPECT_PYTHON_CHECK_PASSES(run_python_check(
      "check_xdmf.py", "--paraview " + shell_quote(series.string()) + " " +
                           shell_quote(sph::snapshot_xdmf_path(snapshots[0]).string())));
}
