// Runs from the user's own initial conditions (problem.generator = "file"):
// a run from a file holding a generator's particles ends bit for bit where
// the generator's own run ends; SWIFT's makeIC layouts (float32 fields, IDs
// from 1, BoxSize of one or three values) run; and bad files stop with one
// line, exit status 2, naming the dataset and the row, before anything is
// written.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "../support/messages.hpp"
#include "../support/python.hpp"
#include "../support/scene_runner.hpp"
#include "sph/kernel.hpp"
#include "sph/problems.hpp"
#include "sph/snapshot.hpp"

namespace {

using namespace sph;
using namespace sph::testing_support;
namespace fs = std::filesystem;

const std::vector<std::string> kSod{"problem.resolution=80", "time.end=0.02", "output.every=0.01"};

// The same scene with its [problem] table replaced by the file generator's.
Scene from_file(const Scene& scene, const fs::path& file, const fs::path& folder) {
  std::string toml = scene.config.to_toml();
  const auto begin = toml.find("[problem]");
  const auto end = toml.find("\n[", begin + 1);
  toml.replace(begin, end - begin,
               "[problem]\ngenerator = \"file\"\nfile = \"" + file.string() +
                   "\"\ndimension = " + std::to_string(scene.dimension) + "\n");
  const fs::path path = folder / (scene.name + "_from_file.toml");
  std::ofstream(path) << toml;
  return load_scene(path);
}

template <typename A>
bool same_bits(const A& a, const A& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), sizeof(typename A::Scalar) * a.size()) == 0;
}

// ---- writing SWIFT-style files with the HDF5 C API, as makeIC.py does with h5py

struct IcFile {
  std::vector<double> box{2.0};  // BoxSize as SWIFT's Sod 1D writes it
  std::vector<int> dimension{1};
  std::vector<double> coordinates;  // N x 3
  std::vector<float> velocities;    // N x 3, float32 as in SWIFT's Sedov makeIC
  std::vector<float> masses, smoothing_lengths, internal_energies;
  std::vector<std::uint64_t> ids;
  hsize_t coordinate_columns = 3;
  bool write_energies = true;
};

template <typename T>
void write_array(hid_t group, const char* name, hid_t type, const std::vector<T>& values,
                 hsize_t rows, hsize_t columns) {
  const hsize_t dims[2] = {rows, columns};
  const hid_t space = H5Screate_simple(columns == 1 ? 1 : 2, dims, nullptr);
  const hid_t d = H5Dcreate2(group, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
  H5Dclose(d);
  H5Sclose(space);
}

template <typename T>
void write_header_attribute(hid_t group, const char* name, hid_t type, const std::vector<T>& v) {
  const hsize_t n = v.size();
  const hid_t space = n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  const hid_t a = H5Acreate2(group, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, type, v.data());
  H5Aclose(a);
  H5Sclose(space);
}

void write_ic(const fs::path& path, const IcFile& ic) {
  const hsize_t n = ic.masses.size();
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t header = H5Gcreate2(file, "Header", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  write_header_attribute(header, "BoxSize", H5T_NATIVE_DOUBLE, ic.box);
  write_header_attribute(header, "Dimension", H5T_NATIVE_INT, ic.dimension);
  write_header_attribute(header, "Time", H5T_NATIVE_DOUBLE, std::vector<double>{0.0});
  write_header_attribute(header, "NumPart_ThisFile", H5T_NATIVE_UINT64,
                         std::vector<std::uint64_t>{n, 0, 0, 0, 0, 0, 0});
  H5Gclose(header);
  const hid_t part = H5Gcreate2(file, "PartType0", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  write_array(part, "Coordinates", H5T_NATIVE_DOUBLE, ic.coordinates, n, ic.coordinate_columns);
  write_array(part, "Velocities", H5T_NATIVE_FLOAT, ic.velocities, n, 3);
  write_array(part, "Masses", H5T_NATIVE_FLOAT, ic.masses, n, 1);
  write_array(part, "SmoothingLength", H5T_NATIVE_FLOAT, ic.smoothing_lengths, n, 1);
  if (ic.write_energies)
    write_array(part, "InternalEnergy", H5T_NATIVE_FLOAT, ic.internal_energies, n, 1);
  write_array(part, "ParticleIDs", H5T_NATIVE_UINT64, ic.ids, n, 1);
  H5Gclose(part);
  H5Fclose(file);
}

// A generator's particles in SWIFT's makeIC layout: float32 fields, IDs
// from 1, SWIFT's h = 2 sigma times ours, the box from 0.
template <int D>
IcFile swift_layout(const InitialState<D>& state, double swift_h_per_h) {
  const Particles<D>& p = state.particles;
  IcFile ic;
  ic.dimension = {D};
  ic.box.clear();
  for (int k = 0; k < D; ++k) ic.box.push_back(state.domain.upper[k] - state.domain.lower[k]);
  for (int k = D; k < 3 && D > 1; ++k) ic.box.push_back(1.0);  // SWIFT pads to three
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      ic.coordinates.push_back(k < D ? p.position(k, i) - state.domain.lower[k] : 0.0);
      ic.velocities.push_back(k < D ? static_cast<float>(p.velocity(k, i)) : 0.f);
    }
    ic.masses.push_back(static_cast<float>(p.mass[i]));
    ic.internal_energies.push_back(static_cast<float>(p.internal_energy[i]));
    ic.smoothing_lengths.push_back(static_cast<float>(p.smoothing_length[i] * swift_h_per_h));
    ic.ids.push_back(static_cast<std::uint64_t>(i + 1));
  }
  return ic;
}

}  // namespace

TEST(FileInitialConditions, RunFromAFileOfTheGeneratorsParticlesMatchesBitForBit) {
  const Scene generated = named_scene("sod", kSod);
  TempFolder folder("file_ic_bitwise"), a("file_ic_bitwise_generator"), b("file_ic_bitwise_file");
  fs::create_directories(folder.path());
  // The file: the generator's particles before any step, as this code writes them.
  const InitialState<1> state = generate_initial_state<1>(generated);
  const fs::path file = folder.path() / "sod_ic.h5";
  SnapshotInfo info;
  info.scene_name = "sod_ic";
  write_snapshot<1>(file, state.particles, state.domain, info);
  const Scene from = from_file(generated, file, folder.path());
  EXPECT_EQ(from.generator, "file");

  const RunResult expected = run_in(generated, a.path());
  const RunResult got = run_in(from, b.path());
  ASSERT_EQ(expected.snapshots.size(), got.snapshots.size());
  EXPECT_EQ(expected.steps, got.steps);
  for (std::size_t k = 0; k < expected.snapshots.size(); ++k) {
    const Snapshot<1> x = read_snapshot<1>(expected.snapshots[k]);
    const Snapshot<1> y = read_snapshot<1>(got.snapshots[k]);
    EXPECT_EQ(x.info.time, y.info.time) << k;
    EXPECT_TRUE(same_bits(x.particles.position, y.particles.position)) << k;
    EXPECT_TRUE(same_bits(x.particles.velocity, y.particles.velocity)) << k;
    EXPECT_TRUE(same_bits(x.particles.internal_energy, y.particles.internal_energy)) << k;
    EXPECT_TRUE(same_bits(x.particles.density, y.particles.density)) << k;
    EXPECT_TRUE(same_bits(x.particles.smoothing_length, y.particles.smoothing_length)) << k;
    EXPECT_TRUE(same_bits(x.particles.id, y.particles.id)) << k;
    EXPECT_TRUE(x.domain.lower == y.domain.lower && x.domain.upper == y.domain.upper);
  }
}

TEST(FileInitialConditions, SwiftMakeIcLayoutRunsCloseToTheGenerator) {
  // float32 fields and SWIFT's h: the same run to float precision, not bitwise.
  const Scene generated = named_scene("sod", kSod);
  TempFolder folder("file_ic_swift"), a("file_ic_swift_generator"), b("file_ic_swift_file");
  fs::create_directories(folder.path());
  const InitialState<1> state = generate_initial_state<1>(generated);
  const double swift_h_per_h = 2.0 * generated.kernel.standard_deviation();
  const fs::path file = folder.path() / "sodShock.hdf5";
  write_ic(file, swift_layout(state, swift_h_per_h));
  const InitialState<1> read = generate_initial_state<1>(from_file(generated, file, folder.path()));
  ASSERT_EQ(read.particles.size(), state.particles.size());
  EXPECT_EQ(read.particles.id[0], 1);
  EXPECT_NEAR(read.particles.smoothing_length[7] / state.particles.smoothing_length[7], 1.0, 1e-6);
  EXPECT_EQ(read.domain.lower[0], 0.0);
  EXPECT_EQ(read.domain.upper[0], state.domain.upper[0] - state.domain.lower[0]);

  const RunResult expected = run_in(generated, a.path());
  const RunResult got = run_in(from_file(generated, file, folder.path()), b.path());
  const Snapshot<1> x = read_snapshot<1>(expected.snapshots.back());
  const Snapshot<1> y = read_snapshot<1>(got.snapshots.back());
  ASSERT_EQ(x.particles.size(), y.particles.size());
  const double worst = (x.particles.density - y.particles.density).cwiseAbs().maxCoeff() /
                       x.particles.density.maxCoeff();
  EXPECT_LT(worst, 1e-5);
}

// ---- bad files, through the command line as a user meets them

namespace {

struct BadFile {
  const char* name;
  void (*spoil)(IcFile&);
  const char* dataset;  // what the message must name
  const char* detail;   // and this
};

void PrintTo(const BadFile& c, std::ostream* out) {
  *out << c.name;
}

class FileInitialConditionsBad : public ::testing::TestWithParam<BadFile> {};

TEST_P(FileInitialConditionsBad, StopsWithOneLineNamingTheDatasetAndRow) {
  const BadFile& c = GetParam();
  const Scene generated = named_scene("sod", kSod);
  TempFolder folder(std::string("file_ic_bad_") + c.name);
  fs::create_directories(folder.path());
  IcFile ic = swift_layout(generate_initial_state<1>(generated), 1.0);
  c.spoil(ic);
  const fs::path file = folder.path() / "ic.hdf5";
  write_ic(file, ic);
  ASSERT_EQ(from_file(generated, file, folder.path()).generator, "file");  // writes the scene
  const fs::path scene = folder.path() / "sod_from_file.toml";
  const fs::path out = folder.path() / "out";
  const auto r = run_command(shell_quote(SPH_BINARY) + " run " + shell_quote(scene.string()) +
                             " --quiet --out " + shell_quote(out.string()));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_TRUE(contains(r.output, file.string()));
  EXPECT_TRUE(contains(r.output, c.dataset));
  EXPECT_TRUE(contains(r.output, c.detail));
  EXPECT_FALSE(fs::exists(out)) << "nothing is written for bad input";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, FileInitialConditionsBad,
    ::testing::Values(BadFile{"negative_mass", [](IcFile& ic) { ic.masses[3] = -1.f; },
                              "PartType0/Masses", "row 3 is -1; masses must be positive"},
                      BadFile{"nan_energy", [](IcFile& ic) { ic.internal_energies[5] = NAN; },
                              "PartType0/InternalEnergy", "row 5 is nan"},
                      BadFile{"zero_energy", [](IcFile& ic) { ic.internal_energies[0] = 0.f; },
                              "PartType0/InternalEnergy", "row 0 is 0"},
                      BadFile{"outside_box", [](IcFile& ic) { ic.coordinates[3 * 2] = 2.5; },
                              "PartType0/Coordinates",
                              "row 2 is at x = 2.5; positions must lie in the box [0, 2)"},
                      BadFile{"infinite_velocity",
                              [](IcFile& ic) { ic.velocities[3 * 4] = INFINITY; },
                              "PartType0/Velocities", "row 4 is inf"},
                      BadFile{"duplicate_id", [](IcFile& ic) { ic.ids[6] = ic.ids[1]; },
                              "PartType0/ParticleIDs",
                              "row 6 is 2; particle IDs must be unique, and row 1 has the same"},
                      BadFile{"wrong_shape",
                              [](IcFile& ic) {
                                ic.coordinates.resize(ic.masses.size() * 2);
                                ic.coordinate_columns = 2;
                              },
                              "PartType0/Coordinates", "expected (90, 3) or (90, 1)"},
                      BadFile{"missing_energy", [](IcFile& ic) { ic.write_energies = false; },
                              "PartType0/InternalEnergy", "missing dataset"},
                      BadFile{"wrong_dimension", [](IcFile& ic) { ic.dimension = {3}; },
                              "Header/Dimension", "set problem.dimension = 3"},
                      BadFile{"bad_box", [](IcFile& ic) { ic.box = {-2.0}; }, "Header/BoxSize",
                              "must be positive"}),
    [](const ::testing::TestParamInfo<BadFile>& info) { return std::string(info.param.name); });

}  // namespace

TEST(FileInitialConditions, MissingFileAndMissingKeyAreBadInput) {
  const Scene generated = named_scene("sod", kSod);
  TempFolder folder("file_ic_missing");
  fs::create_directories(folder.path());
  const std::string message = config_error_of([&] {
    generate_initial_state<1>(from_file(generated, folder.path() / "nowhere.hdf5", folder.path()));
  });
  EXPECT_TRUE(contains(message, "nowhere.hdf5"));
  EXPECT_TRUE(contains(message, "does not exist"));
  const std::string no_key =
      config_error_of([&] { generate_initial_state<1>(from_file(generated, "", folder.path())); });
  EXPECT_TRUE(contains(no_key, "problem.file is required"));
}

// The README's example scenes for SWIFT's Sod and Sedov ICs load and build
// their particles from files of the layout SWIFT's makeIC.py scripts write.
TEST(FileInitialConditions, ExampleScenesForSwiftsIcsBuildTheirParticles) {
  TempFolder folder("file_ic_examples");
  fs::create_directories(folder.path());
  const fs::path examples = fs::path(SPH_SOURCE_DIR) / "docs" / "examples";
  {
    const InitialState<1> sod = generate_initial_state<1>(named_scene("sod", kSod));
    const fs::path file = folder.path() / "sodShock.hdf5";
    write_ic(file, swift_layout(sod, 1.0));
    const Scene scene =
        load_scene(examples / "swift_sod_1d.toml", {"problem.file=\"" + file.string() + "\""});
    EXPECT_EQ(generate_initial_state<1>(scene).particles.size(), sod.particles.size());
  }
  {
    const InitialState<3> sedov =
        generate_initial_state<3>(named_scene("sedov", {"problem.resolution=8"}));
    const fs::path file = folder.path() / "sedov.hdf5";
    write_ic(file, swift_layout(sedov, 1.0));
    const Scene scene =
        load_scene(examples / "swift_sedov_3d.toml", {"problem.file=\"" + file.string() + "\""});
    const InitialState<3> read = generate_initial_state<3>(scene);
    EXPECT_EQ(read.particles.size(), 512);
    EXPECT_TRUE(read.domain.upper == Vec<3>::Ones());
  }
}
