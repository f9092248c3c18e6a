// Snapshot writer and reader on the HDF5 1.10 C API. The layout is described
// in include/sph/snapshot.hpp; the particle fields come from one table below.
#include "sph/snapshot.hpp"

#include <fcntl.h>
#include <hdf5.h>
#ifdef SPH_WITH_MPI
#include <mpi.h>
#endif
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <type_traits>
#include <utility>
#include <variant>

#include "sph/atomic_file.hpp"
#include "sph/config.hpp"
#include "sph/provenance.hpp"

namespace sph {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------- the field table

template <int D>
using Member =
    std::variant<VecArray<D> Particles<D>::*, ScalarArray Particles<D>::*, IdArray Particles<D>::*>;

// Powers of the base units (mass, length, time) in a field's unit, which
// swiftsimio reads from each dataset's "U_M exponent" ... attributes.
struct UnitPowers {
  double mass = 0, length = 0, time = 0;
};
constexpr UnitPowers kNone{};
constexpr UnitPowers kLength{0, 1, 0};
constexpr UnitPowers kMass{1, 0, 0};
constexpr UnitPowers kVelocity{0, 1, -1};
constexpr UnitPowers kAcceleration{0, 1, -2};
constexpr UnitPowers kSpecificEnergy{0, 2, -2};
constexpr UnitPowers kSpecificEnergyRate{0, 2, -3};
constexpr UnitPowers kDensity{1, -3, 0};
constexpr UnitPowers kPressure{1, -1, -2};
constexpr UnitPowers kInverseTime{0, 0, -1};

// A reader's copy of a field: written as member * factor(info), never read
// back (the exact value is another field). Readers disagree on what a
// smoothing length is, so each gets the one it assumes.
using ReaderScale = double (*)(const SnapshotInfo&);
double support_radius_per_h(const SnapshotInfo& info) {
  return info.kernel_support;
}
double swift_h_per_h(const SnapshotInfo& info) {
  return 2.0 * info.kernel_standard_deviation;
}

template <int D>
struct Field {
  const char* name;         // dataset: SWIFT's current (plural) name
  const char* legacy_name;  // soft link for yt 4.1, which reads SWIFT's old names; or nullptr
  const char* description;
  Member<D> member;
  UnitPowers units;
  // Optional fields (an effect's per-particle state) are written only when
  // the run has them and read only when the file has them.
  bool optional = false;
  ReaderScale reader_scale = nullptr;
  // Read instead in files of the earlier layout (HydroScheme without
  // "Code kernel eta"), where this field had that name.
  const char* earlier_name = nullptr;
};

// Adding a field to snapshots is one line here.
template <int D>
const std::vector<Field<D>>& field_table() {
  using P = Particles<D>;
  static const std::vector<Field<D>> table{
      {"Coordinates", nullptr, "Positions, N x 3; axes beyond Dimension are zero", &P::position,
       kLength},
      {"Velocities", nullptr, "Velocities, N x 3; axes beyond Dimension are zero", &P::velocity,
       kVelocity},
      {"Masses", nullptr, "Particle masses", &P::mass, kMass},
      {"CodeSmoothingLengths", nullptr,
       "This code's smoothing length h (support radius H*h, HydroScheme); exact, for restarts",
       &P::smoothing_length, kLength, false, nullptr, "SmoothingLengths"},
      {"SmoothingLengths", nullptr,
       "SWIFT's smoothing length 2 sigma (support radius gamma*h, HydroScheme), as swiftsimio "
       "reads it",
       &P::smoothing_length, kLength, false, swift_h_per_h},
      {"SmoothingLength", nullptr,
       "Kernel support radius H*h, which yt reads as its smoothing length", &P::smoothing_length,
       kLength, false, support_radius_per_h},
      {"InternalEnergies", "InternalEnergy", "Specific internal energy u", &P::internal_energy,
       kSpecificEnergy},
      {"Densities", "Density", "SPH density", &P::density, kDensity},
      {"Pressures", "Pressure", "Pressure from the equation of state", &P::pressure, kPressure},
      {"ParticleIDs", nullptr, "Unique particle identifiers", &P::id, kNone},
      // The rest lets a restart continue exactly where the run was.
      {"Accelerations", nullptr, "Acceleration of the last evaluation, N x 3", &P::acceleration,
       kAcceleration},
      {"InternalEnergyRates", nullptr, "du/dt of the last evaluation", &P::du_dt,
       kSpecificEnergyRate},
      {"SoundSpeeds", nullptr, "Sound speed", &P::sound_speed, kVelocity},
      {"GradHTerms", nullptr, "Grad-h factor Omega (Price 2012)", &P::omega, kNone},
      {"SignalVelocities", nullptr, "Largest pair signal velocity", &P::signal_velocity, kVelocity},
      {"ViscosityAlphas", nullptr, "Time-dependent viscosity parameter alpha_i", &P::alpha, kNone,
       true},
      {"PreviousVelocityDivergences", nullptr,
       "Cullen & Dehnen switch: div v of the last step, for d(div v)/dt",
       &P::velocity_divergence_previous, kInverseTime, true},
      {"ConductivityAlphas", nullptr, "Time-dependent conductivity parameter alpha_u,i",
       &P::alpha_u, kNone, true},
      // The gradient pass's results: with individual steps a particle that
      // is not active keeps them, so a restart needs them as they were.
      {"VelocityDivergences", nullptr, "div v of the last evaluation", &P::velocity_divergence,
       kInverseTime, true},
      {"VelocityCurls", nullptr, "|curl v| of the last evaluation", &P::velocity_curl, kInverseTime,
       true},
      {"ViscosityLimiters", nullptr, "Cullen & Dehnen limiter xi_i of the last evaluation",
       &P::viscosity_limiter, kNone, true},
      {"EnergyLaplacians", nullptr, "Laplacian of u of the last evaluation", &P::energy_laplacian,
       UnitPowers{0, 0, -2}, true},
      {"TimeBins", nullptr,
       "Individual time steps: the bin b of each particle's last step, dt = interval / 2^b",
       &P::time_bin, kNone, true},
  };
  return table;
}

template <int D>
Eigen::Index particle_count(const Particles<D>& p, const Member<D>& m) {
  return std::visit(
      [&](auto member) -> Eigen::Index {
        const auto& a = p.*member;
        if constexpr (std::is_same_v<std::decay_t<decltype(a)>, VecArray<D>>) return a.cols();
        return a.size();
      },
      m);
}

// ---------------------------------------------------------------- HDF5 plumbing

class Hid {
 public:
  using Closer = herr_t (*)(hid_t);
  Hid() = default;
  Hid(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Hid(Hid&& other) noexcept
      : id_(std::exchange(other.id_, H5I_INVALID_HID)), closer_(other.closer_) {}
  Hid& operator=(Hid&& other) noexcept {
    if (this != &other) {
      close();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
      closer_ = other.closer_;
    }
    return *this;
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  ~Hid() { close(); }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  herr_t close() {
    herr_t status = 0;
    if (id_ >= 0) status = closer_(id_);
    id_ = H5I_INVALID_HID;
    return status;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

void silence_hdf5() {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

// The innermost HDF5 error description, which usually says why (errno text,
// "already exists"), then clears the stack.
std::string hdf5_detail() {
  std::string detail;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned n, const H5E_error2_t* error, void* data) -> herr_t {
        if (n == 0 && error->desc != nullptr) *static_cast<std::string*>(data) = error->desc;
        return 0;
      },
      &detail);
  H5Eclear2(H5E_DEFAULT);
  // A system error's description spans lines and dumps buffer addresses;
  // its errno text is what a user needs, on the one line of the message.
  const std::string marker = "error message = '";
  if (const auto at = detail.find(marker); at != std::string::npos) {
    const auto start = at + marker.size();
    detail = detail.substr(start, detail.find('\'', start) - start);
  }
  std::replace(detail.begin(), detail.end(), '\n', ' ');
  return detail.empty() ? std::string() : " (HDF5: " + detail + ")";
}

template <typename T>
struct H5Types;
template <>
struct H5Types<double> {
  static hid_t memory() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
};
template <>
struct H5Types<int> {
  static hid_t memory() { return H5T_NATIVE_INT; }
  static hid_t file() { return H5T_STD_I32LE; }
};
template <>
struct H5Types<std::int64_t> {
  static hid_t memory() { return H5T_NATIVE_INT64; }
  static hid_t file() { return H5T_STD_I64LE; }
};
template <>
struct H5Types<std::uint64_t> {
  static hid_t memory() { return H5T_NATIVE_UINT64; }
  static hid_t file() { return H5T_STD_U64LE; }
};

std::string number_text(double value) {
  std::array<char, 64> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

// One open snapshot file, with every failure reported against its path.
class File {
 public:
  // `kind` names the file in messages; a file given as input (initial
  // conditions) reports its faults as ConfigError, bad input.
  explicit File(fs::path path, std::string kind = "snapshot", bool input = false)
      : path_(std::move(path)), kind_(std::move(kind)), input_(input) {}

  [[noreturn]] void fail(const std::string& what) const {
    const std::string message = kind_ + " '" + path_.string() + "': " + what + hdf5_detail();
    if (input_) throw ConfigError(message);
    throw std::runtime_error(message);
  }
  Hid check(hid_t id, Hid::Closer closer, const std::string& what) const {
    if (id < 0) fail(what);
    return Hid(id, closer);
  }
  void check(herr_t status, const std::string& what) const {
    if (status < 0) fail(what);
  }

  const fs::path& path() const { return path_; }
  hid_t id() const { return file_.get(); }

  // ---- writing

  // The file is built in memory (the core driver, no backing store) and
  // written to disk by write_image(): HDF5 itself never touches the disk when
  // writing, so a full disk is an ordinary write() error, and a close that
  // fails can never leave a half-closed file that HDF5's exit handler then
  // trips over (it crashed in H5F__close_cb when H5Fclose failed on ENOSPC).
  void create() {
    Hid fapl = check(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "cannot create file access list");
    // Objects may use the 1.8 format (large attributes for the scene text,
    // attribute creation order) and HDF5 1.8 readers can open the file. The
    // lower bound stays at the earliest format: with a 1.8 superblock (v2)
    // the image H5Fget_file_image returns has a wrong superblock checksum
    // (HDF5 1.10.8; the round-trip tests catch it).
    check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_EARLIEST, H5F_LIBVER_V18),
          "cannot select the HDF5 1.8 file format");
    check(H5Pset_fapl_core(fapl.get(), std::size_t{1} << 20, 0), "cannot select the core driver");
    file_ = check(H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose,
                  "cannot create the file in memory");
  }

#ifdef SPH_WITH_MPI
  // A file every rank of MPI_COMM_WORLD writes at once (MPI-IO): each writes
  // rows [offset, offset + its rows) of every particle dataset, of `total`.
  // Collective: every rank makes the same calls in the same order.
  void create_collective(std::int64_t offset, std::int64_t total) {
    Hid fapl = check(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "cannot create file access list");
    check(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_EARLIEST, H5F_LIBVER_V18),
          "cannot select the HDF5 1.8 file format");
    check(H5Pset_fapl_mpio(fapl.get(), MPI_COMM_WORLD, MPI_INFO_NULL),
          "cannot select the MPI-IO driver");
    file_ = check(H5Fcreate(path_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()), H5Fclose,
                  "cannot create the file");
    collective_ = true;
    offset_ = static_cast<hsize_t>(offset);
    total_ = static_cast<hsize_t>(total);
  }
  void close() {
    check(file_.close(), "cannot close the file");
  }
#endif

  // The bytes of the finished file; closes it (once, whatever happens).
  std::vector<char> image_and_close() {
    check(H5Fflush(file_.get(), H5F_SCOPE_GLOBAL), "cannot flush the file");
    const ssize_t size = H5Fget_file_image(file_.get(), nullptr, 0);
    if (size < 0) fail("cannot size the file image");
    std::vector<char> bytes(static_cast<std::size_t>(size));
    if (H5Fget_file_image(file_.get(), bytes.data(), bytes.size()) != size)
      fail("cannot copy the file image");
    check(file_.close(), "cannot close the file");
    return bytes;
  }

  Hid create_group(const std::string& name) const {
    Hid gcpl = check(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, "cannot create group property list");
    // Parameters and RunSummary read back in the order written.
    check(H5Pset_attr_creation_order(gcpl.get(), H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED),
          "cannot track attribute order");
    return check(H5Gcreate2(file_.get(), name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT),
                 H5Gclose, "cannot create group " + name);
  }

  template <typename T>
  void write_attribute(hid_t object, const std::string& where, const std::string& name,
                       const T* values, hsize_t count) const {
    const std::string what = "cannot write attribute " + where + "/" + name;
    // Always an array, a single value too: SWIFT writes 1-element arrays and
    // swiftsimio reads value[0]; yt converts them with float() and int().
    Hid space = check(H5Screate_simple(1, &count, nullptr), H5Sclose, what);
    Hid attribute = check(
        H5Acreate2(object, name.c_str(), H5Types<T>::file(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
        H5Aclose, what);
    check(H5Awrite(attribute.get(), H5Types<T>::memory(), values), what);
  }
  template <typename T>
  void write_attribute(hid_t object, const std::string& where, const std::string& name,
                       const T& value) const {
    write_attribute(object, where, name, &value, 1);
  }
  template <typename T, std::size_t N>
  void write_attribute(hid_t object, const std::string& where, const std::string& name,
                       const std::array<T, N>& values) const {
    write_attribute(object, where, name, values.data(), N);
  }

  // Fixed-length, null-padded UTF-8: h5py returns bytes, which yt 4.1 decodes.
  void write_string(hid_t object, const std::string& where, const std::string& name,
                    const std::string& value) const {
    const std::string what = "cannot write attribute " + where + "/" + name;
    if (value.find('\0') != std::string::npos) fail(what + ": the text contains a NUL character");
    Hid type = check(H5Tcopy(H5T_C_S1), H5Tclose, what);
    check(H5Tset_size(type.get(), std::max<std::size_t>(value.size(), 1)), what);
    check(H5Tset_strpad(type.get(), H5T_STR_NULLPAD), what);
    check(H5Tset_cset(type.get(), H5T_CSET_UTF8), what);
    Hid space = check(H5Screate(H5S_SCALAR), H5Sclose, what);
    Hid attribute =
        check(H5Acreate2(object, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
              H5Aclose, what);
    const char empty = '\0';
    check(H5Awrite(attribute.get(), type.get(), value.empty() ? &empty : value.data()), what);
  }

  template <typename T>
  void write_dataset(hid_t group, const std::string& where, const std::string& name,
                     const T* values, hsize_t rows, hsize_t columns, const std::string& description,
                     const UnitPowers& units) const {
    const std::string what = "cannot write dataset " + where + "/" + name;
    const int rank = columns == 1 ? 1 : 2;
    const std::array<hsize_t, 2> dims{collective_ ? total_ : rows, columns};
    Hid space = check(H5Screate_simple(rank, dims.data(), nullptr), H5Sclose, what);
    Hid dataset = check(H5Dcreate2(group, name.c_str(), H5Types<T>::file(), space.get(),
                                   H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                        H5Dclose, what);
    if (collective_) {
#ifdef SPH_WITH_MPI
      // This rank's rows of the whole; every rank writes, collectively.
      const std::array<hsize_t, 2> start{offset_, 0}, count{rows, columns};
      check(H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                                nullptr),
            what);
      Hid memory = check(H5Screate_simple(rank, count.data(), nullptr), H5Sclose, what);
      Hid transfer = check(H5Pcreate(H5P_DATASET_XFER), H5Pclose, what);
      check(H5Pset_dxpl_mpio(transfer.get(), H5FD_MPIO_COLLECTIVE), what);
      check(H5Dwrite(dataset.get(), H5Types<T>::memory(), memory.get(), space.get(), transfer.get(),
                     values),
            what);
#endif
    } else if (rows > 0) {
      check(H5Dwrite(dataset.get(), H5Types<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values),
            what);
    }
    write_unit_attributes(dataset.get(), where + "/" + name, description, units);
  }

  // What SWIFT writes on every particle dataset, and swiftsimio reads: the
  // unit as powers of the base units, the cosmological scalings (none here),
  // and the factor to cgs (1: the Units group's base units are all 1).
  void write_unit_attributes(hid_t dataset, const std::string& where,
                             const std::string& description, const UnitPowers& units) const {
    write_string(dataset, where, "Description", description);
    write_attribute(dataset, where, "U_M exponent", units.mass);
    write_attribute(dataset, where, "U_L exponent", units.length);
    write_attribute(dataset, where, "U_t exponent", units.time);
    write_attribute(dataset, where, "U_I exponent", 0.0);
    write_attribute(dataset, where, "U_T exponent", 0.0);
    write_attribute(dataset, where, "a-scale exponent", 0.0);
    write_attribute(dataset, where, "h-scale exponent", 0.0);
    write_attribute(dataset, where,
                    "Conversion factor to CGS (not including cosmological corrections)", 1.0);
    write_attribute(dataset, where,
                    "Conversion factor to physical CGS (including cosmological corrections)", 1.0);
    write_string(dataset, where, "Expression for physical CGS units", cgs_expression(units));
    write_string(dataset, where, "Lossy compression filter", "None");
    write_attribute(dataset, where, "Value stored as physical", 0);
    write_attribute(dataset, where, "Property can be converted to comoving", 1);
  }

  static std::string cgs_expression(const UnitPowers& units) {
    std::string code, cgs;
    const auto term = [&](double power, const char* code_name, const char* cgs_name) {
      if (power == 0) return;
      const std::string exponent = power == 1 ? "" : "^" + number_text(power);
      code += std::string(code.empty() ? "" : " ") + code_name + exponent;
      cgs += std::string(cgs.empty() ? "" : " ") + cgs_name + exponent;
    };
    term(units.mass, "U_M", "g");
    term(units.length, "U_L", "cm");
    term(units.time, "U_t", "s");
    if (code.empty()) return "[ - ] ";
    return code + " [ " + cgs + " ]";
  }

  // ---- reading

  void open() {
    std::error_code ec;
    const fs::file_status status = fs::status(path_, ec);
    if (!fs::exists(status)) fail("file does not exist");
    if (fs::is_directory(status)) fail("is a folder, not a file");
    if (std::FILE* probe = std::fopen(path_.c_str(), "rb")) {
      std::fclose(probe);
    } else {
      fail(std::string("file is unreadable: ") + std::strerror(errno));
    }
    const htri_t is_hdf5 = H5Fis_hdf5(path_.c_str());
    if (is_hdf5 == 0) fail("not an HDF5 file");
    if (is_hdf5 < 0) fail("cannot read the file");
    file_ = check(H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose,
                  "cannot open the HDF5 file");
  }

  bool has_link(hid_t location, const std::string& name) const {
    return H5Lexists(location, name.c_str(), H5P_DEFAULT) > 0;
  }

  Hid open_group(const std::string& name) const {
    if (!has_link(file_.get(), name)) fail("missing group " + name);
    return check(H5Gopen2(file_.get(), name.c_str(), H5P_DEFAULT), H5Gclose,
                 "cannot open group " + name);
  }

  Hid open_attribute(hid_t object, const std::string& where, const std::string& name) const {
    if (H5Aexists(object, name.c_str()) <= 0) fail("missing attribute " + where + "/" + name);
    return check(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose,
                 "cannot open attribute " + where + "/" + name);
  }

  template <typename T>
  std::vector<T> read_attribute(hid_t object, const std::string& where, const std::string& name,
                                hssize_t count) const {
    const std::string what = "cannot read attribute " + where + "/" + name;
    Hid attribute = open_attribute(object, where, name);
    Hid space = check(H5Aget_space(attribute.get()), H5Sclose, what);
    const hssize_t found = H5Sget_simple_extent_npoints(space.get());
    if (found != count)
      fail("attribute " + where + "/" + name + " has " + std::to_string(found) +
           " values, expected " + std::to_string(count));
    std::vector<T> values(static_cast<std::size_t>(count));
    check(H5Aread(attribute.get(), H5Types<T>::memory(), values.data()), what);
    return values;
  }
  template <typename T>
  T read_scalar(hid_t object, const std::string& where, const std::string& name) const {
    return read_attribute<T>(object, where, name, 1).front();
  }

  // Accepts fixed- and variable-length strings, so files edited with h5py read too.
  std::string read_string(hid_t object, const std::string& where, const std::string& name) const {
    const std::string what = "cannot read string attribute " + where + "/" + name;
    Hid attribute = open_attribute(object, where, name);
    Hid file_type = check(H5Aget_type(attribute.get()), H5Tclose, what);
    if (H5Tget_class(file_type.get()) != H5T_STRING)
      fail("attribute " + where + "/" + name + " is not a string");
    Hid space = check(H5Aget_space(attribute.get()), H5Sclose, what);
    if (H5Sget_simple_extent_npoints(space.get()) != 1)
      fail("attribute " + where + "/" + name + " is not a single string");
    Hid type = check(H5Tcopy(H5T_C_S1), H5Tclose, what);
    check(H5Tset_cset(type.get(), H5Tget_cset(file_type.get())), what);
    if (H5Tis_variable_str(file_type.get()) > 0) {
      check(H5Tset_size(type.get(), H5T_VARIABLE), what);
      char* text = nullptr;
      check(H5Aread(attribute.get(), type.get(), &text), what);
      std::string value = text != nullptr ? text : "";
      H5free_memory(text);
      return value;
    }
    const std::size_t size = H5Tget_size(file_type.get());
    check(H5Tset_size(type.get(), size), what);
    check(H5Tset_strpad(type.get(), H5T_STR_NULLPAD), what);
    std::string value(size, '\0');
    check(H5Aread(attribute.get(), type.get(), value.data()), what);
    value.resize(value.find('\0') == std::string::npos ? size : value.find('\0'));
    return value;
  }

  // Attribute names of an object, in creation order when it was tracked.
  std::vector<std::string> attribute_names(hid_t object, const std::string& where) const {
    std::vector<std::string> names;
    const auto collect = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
      static_cast<std::vector<std::string>*>(data)->emplace_back(name);
      return 0;
    };
    hsize_t index = 0;
    if (H5Aiterate2(object, H5_INDEX_CRT_ORDER, H5_ITER_INC, &index, collect, &names) < 0) {
      H5Eclear2(H5E_DEFAULT);
      names.clear();
      index = 0;
      check(H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_INC, &index, collect, &names),
            "cannot list the attributes of " + where);
    }
    return names;
  }

  template <typename T>
  void read_dataset(hid_t group, const std::string& where, const std::string& name, T* values,
                    hsize_t rows, hsize_t columns) const {
    const std::string full = where + "/" + name;
    if (!has_link(group, name)) fail("missing dataset " + full);
    Hid dataset =
        check(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose, "cannot open dataset " + full);
    Hid space = check(H5Dget_space(dataset.get()), H5Sclose, "cannot read dataset " + full);
    std::array<hsize_t, 2> dims{0, 0};
    const int rank = H5Sget_simple_extent_ndims(space.get());
    const int expected_rank = columns == 1 ? 1 : 2;
    if (rank == expected_rank) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
    if (rank != expected_rank || dims[0] != rows || (rank == 2 && dims[1] != columns)) {
      std::string shape = "(" + std::to_string(rows) + (columns == 1 ? "" : ", 3") + ")";
      fail("dataset " + full + " does not have the shape " + shape +
           " given by Header/NumPart_ThisFile[0]");
    }
    if (rows > 0)
      check(H5Dread(dataset.get(), H5Types<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values),
            "cannot read dataset " + full);
  }

 private:
  fs::path path_;
  std::string kind_;
  bool collective_ = false;
  hsize_t offset_ = 0, total_ = 0;
  bool input_ = false;
  Hid file_;
};

// ---------------------------------------------------------------- layout

template <int D>
std::array<double, 3> padded(const Eigen::Matrix<double, D, 1>& v, double fill) {
  std::array<double, 3> out{fill, fill, fill};
  for (int k = 0; k < D; ++k) out[k] = v[k];
  return out;
}

template <int D>
void write_contents(const File& f, const Particles<D>& p, const Domain<D>& domain,
                    const SnapshotInfo& info, std::int64_t total) {
  const std::int64_t n = total;  // in the file; p holds this rank's rows of them
  const Provenance& run = provenance();
  {
    Hid g = f.create_group("Header");
    const hid_t h = g.get();
    f.write_attribute(h, "Header", "BoxSize", padded<D>(domain.size(), 1.0));
    f.write_attribute(h, "Header", "BoxLower", padded<D>(domain.lower, 0.0));
    f.write_attribute(h, "Header", "BoxUpper", padded<D>(domain.upper, 1.0));
    std::array<int, 3> boundary{1, 1, 1};
    for (int k = 0; k < D; ++k) boundary[k] = domain.periodic(k) ? 0 : 1;
    f.write_attribute(h, "Header", "Boundary", boundary);
    f.write_attribute(h, "Header", "Dimension", D);
    f.write_attribute(h, "Header", "Time", info.time);
    f.write_attribute(h, "Header", "Redshift", 0.0);
    f.write_attribute(h, "Header", "Scale-factor", 1.0);
    f.write_attribute(h, "Header", "Step", info.step);
    f.write_attribute(h, "Header", "NumPart_ThisFile", std::array<std::int64_t, 6>{n});
    f.write_attribute(h, "Header", "NumPart_Total",
                      std::array<std::uint64_t, 6>{static_cast<std::uint64_t>(n)});
    f.write_attribute(h, "Header", "NumPart_Total_HighWord", std::array<std::uint64_t, 6>{});
    f.write_attribute(h, "Header", "NumFilesPerSnapshot", 1);
    f.write_attribute(h, "Header", "MassTable", std::array<double, 6>{});
    f.write_string(h, "Header", "Code", "SWIFT");  // selects yt's SWIFT frontend
    f.write_string(h, "Header", "OutputType", "FullVolume");
    f.write_string(h, "Header", "RunName", info.scene_name);
    f.write_string(h, "Header", "SnapshotDate", run.start_time_swift);
    f.write_string(h, "Header", "Scene", info.scene_name);
    // Not in Units: swiftsimio takes every attribute there for a unit.
    f.write_string(h, "Header", "UnitsComment",
                   "Code units are dimensionless; the Units values are 1 only so that readers "
                   "expecting cgs can load the file.");
  }
  {
    Hid g = f.create_group("Units");
    for (const char* name :
         {"Unit length in cgs (U_L)", "Unit mass in cgs (U_M)", "Unit time in cgs (U_t)",
          "Unit current in cgs (U_I)", "Unit temperature in cgs (U_T)"})
      f.write_attribute(g.get(), "Units", name, 1.0);
  }
  {
    // SWIFT's names where SWIFT has one (swiftsimio's code_info and
    // compiler_info print them), then every provenance entry by its own name.
    Hid g = f.create_group("Code");
    const hid_t h = g.get();
    f.write_string(h, "Code", "Code", "sph");
    f.write_string(h, "Code", "Code Version", run.version);
    f.write_string(h, "Code", "Git Branch", "unknown");
    f.write_string(h, "Code", "Git Revision", run.git_revision);
    f.write_string(h, "Code", "Git Date", "unknown");
    f.write_string(h, "Code", "Compiler Name", run.compiler);
    f.write_string(h, "Code", "Compiler Version", run.compiler);
    f.write_string(h, "Code", "CFLAGS", run.compiler_flags);
    f.write_string(h, "Code", "MPI library", run.mpi_library);
    f.write_string(h, "Code", "HDF5 library version", run.hdf5_version);
    f.write_string(h, "Code", "FFTW library version", "none");
    f.write_string(h, "Code", "GSL library version", "none");
    for (const auto& [key, value] : run.entries()) f.write_string(h, "Code", key, value);
  }
  {
    Hid g = f.create_group("RuntimePars");
    f.write_attribute(g.get(), "RuntimePars", "PeriodicBoundariesOn",
                      domain.any_periodic() ? 1 : 0);
  }
  {
    Hid g = f.create_group("Policy");
    f.write_attribute(g.get(), "Policy", "cosmological integration", 0);  // yt reads this
    f.write_attribute(g.get(), "Policy", "hydro", 1);
  }
  {
    Hid g = f.create_group("HydroScheme");
    const hid_t h = g.get();
    const double gamma_swift = info.kernel_support / swift_h_per_h(info);
    f.write_string(h, "HydroScheme", "Scheme",
                   info.pressure_energy ? "Pressure-energy SPH with grad-h terms (Hopkins 2013)"
                                        : "Density-energy SPH with grad-h terms");
    f.write_attribute(h, "HydroScheme", "Dimension", D);
    f.write_string(h, "HydroScheme", "Kernel function", info.kernel_name);
    f.write_attribute(h, "HydroScheme", "Kernel support factor H", info.kernel_support);
    f.write_attribute(h, "HydroScheme", "Kernel standard deviation / h",
                      info.kernel_standard_deviation);
    f.write_attribute(h, "HydroScheme", "Kernel gamma", gamma_swift);
    f.write_attribute(h, "HydroScheme", "Code kernel eta", info.eta);
    // SWIFT's eta is in SWIFT's h: h_SWIFT = eta_SWIFT (m/rho)^(1/D).
    f.write_attribute(h, "HydroScheme", "Kernel eta", info.eta * swift_h_per_h(info));
    f.write_attribute(h, "HydroScheme", "Adiabatic index", info.gamma);
    f.write_string(
        h, "HydroScheme", "Smoothing length convention",
        "This code's h (support radius H*h, H = " + number_text(info.kernel_support) +
            ") is PartType0/CodeSmoothingLengths. PartType0/SmoothingLengths holds SWIFT's h = "
            "2 sigma = " +
            number_text(swift_h_per_h(info)) +
            " h (support radius gamma*h, gamma = " + number_text(gamma_swift) +
            "), as swiftsimio reads it. PartType0/SmoothingLength holds the support radius H*h, "
            "as yt reads it.");
  }
  f.create_group("SubgridScheme");
  {
    Hid g = f.create_group("Parameters");
    f.write_string(g.get(), "Parameters", "scene_toml", info.scene_toml);
    for (const auto& [key, value] : info.parameters) {
      if (key == "scene_toml") f.fail("the parameter name 'scene_toml' is reserved");
      f.write_string(g.get(), "Parameters", key, value);
    }
  }
  {
    Hid g = f.create_group("RunSummary");
    for (const auto& [key, value] : info.run_summary)
      f.write_attribute(g.get(), "RunSummary", key, value);
  }
  {
    Hid g = f.create_group("PartType0");
    const auto rows = static_cast<hsize_t>(p.size());
    for (const Field<D>& field : field_table<D>()) {
      if (field.optional && particle_count(p, field.member) != p.size()) continue;
      const bool smoothed_pressure = info.pressure_energy && std::string(field.name) == "Pressures";
      const std::string description =
          smoothed_pressure ? "Pressure-energy SPH's pressure, the kernel sum of (gamma - 1) m u"
                            : field.description;
      std::visit(
          [&](auto member) {
            const auto& a = p.*member;
            using Array = std::decay_t<decltype(a)>;
            if constexpr (std::is_same_v<Array, VecArray<D>>) {
              Eigen::Matrix<double, 3, Eigen::Dynamic> full =
                  Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, a.cols());
              full.template topRows<D>() = a;
              f.write_dataset(g.get(), "PartType0", field.name, full.data(), rows, 3, description,
                              field.units);
            } else if constexpr (std::is_same_v<Array, ScalarArray>) {
              const ScalarArray scaled =
                  field.reader_scale != nullptr ? ScalarArray(a * field.reader_scale(info)) : a;
              f.write_dataset(g.get(), "PartType0", field.name, scaled.data(), rows, 1, description,
                              field.units);
            } else {
              f.write_dataset(g.get(), "PartType0", field.name, a.data(), rows, 1, description,
                              field.units);
            }
          },
          field.member);
      if (field.legacy_name != nullptr) {
        const std::string target = std::string("/PartType0/") + field.name;
        f.check(
            H5Lcreate_soft(target.c_str(), g.get(), field.legacy_name, H5P_DEFAULT, H5P_DEFAULT),
            std::string("cannot link PartType0/") + field.legacy_name + " to " + target);
      }
    }
  }
}

int read_dimension(const File& f) {
  Hid header = f.open_group("Header");
  const int dimension = f.read_scalar<int>(header.get(), "Header", "Dimension");
  if (dimension < 1 || dimension > 3)
    f.fail("Header/Dimension is " + std::to_string(dimension) + ", not 1, 2 or 3");
  return dimension;
}

// ---------------------------------------------------------------- XDMF

// What an XDMF description needs of one snapshot, read back from the file
// itself, so that it can only reference datasets that exist.
struct XdmfDataset {
  std::string name;
  std::vector<hsize_t> dims;
  bool integer = false;
  std::size_t bytes = 8;
};
struct XdmfGrid {
  double time = 0;
  std::int64_t particles = 0;
  std::vector<XdmfDataset> datasets;  // hard links of PartType0, in name order
};

XdmfGrid describe_for_xdmf(const File& f) {
  XdmfGrid grid;
  {
    Hid g = f.open_group("Header");
    grid.time = f.read_scalar<double>(g.get(), "Header", "Time");
    grid.particles =
        f.read_attribute<std::int64_t>(g.get(), "Header", "NumPart_ThisFile", 6).front();
  }
  Hid g = f.open_group("PartType0");
  std::vector<std::string> names;
  const auto collect = [](hid_t, const char* name, const H5L_info_t* info, void* data) -> herr_t {
    if (info->type == H5L_TYPE_HARD)
      static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    return 0;
  };
  hsize_t index = 0;
  f.check(H5Literate(g.get(), H5_INDEX_NAME, H5_ITER_INC, &index, collect, &names),
          "cannot list PartType0");
  for (const std::string& name : names) {
    const std::string what = "cannot describe dataset PartType0/" + name;
    Hid dataset = f.check(H5Dopen2(g.get(), name.c_str(), H5P_DEFAULT), H5Dclose, what);
    Hid space = f.check(H5Dget_space(dataset.get()), H5Sclose, what);
    Hid type = f.check(H5Dget_type(dataset.get()), H5Tclose, what);
    XdmfDataset d;
    d.name = name;
    d.dims.resize(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space.get())));
    H5Sget_simple_extent_dims(space.get(), d.dims.data(), nullptr);
    d.integer = H5Tget_class(type.get()) == H5T_INTEGER;
    d.bytes = H5Tget_size(type.get());
    grid.datasets.push_back(d);
  }
  return grid;
}

std::string xdmf_grid_xml(const std::string& h5_reference, const XdmfGrid& grid,
                          const std::string& indent) {
  std::ostringstream out;
  out.precision(17);
  const auto data_item = [&](const XdmfDataset& d) {
    std::string dims;
    for (const hsize_t n : d.dims) {  // piecewise: g++ 12 warns falsely (-Wrestrict) on " " + s
      if (!dims.empty()) dims += ' ';
      dims += std::to_string(n);
    }
    out << indent << "      <DataItem Dimensions=\"" << dims << "\" NumberType=\""
        << (d.integer ? "Int" : "Float") << "\" Precision=\"" << d.bytes << "\" Format=\"HDF\">"
        << h5_reference << ":/PartType0/" << d.name << "</DataItem>\n";
  };
  out << indent << "<Grid Name=\"PartType0\" GridType=\"Uniform\">\n"
      << indent << "  <Time Value=\"" << grid.time << "\"/>\n"
      << indent << "  <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << grid.particles
      << "\"/>\n";
  for (const XdmfDataset& d : grid.datasets) {
    if (d.name != "Coordinates") continue;
    out << indent << "  <Geometry GeometryType=\"XYZ\">\n";
    data_item(d);
    out << indent << "  </Geometry>\n";
  }
  for (const XdmfDataset& d : grid.datasets) {
    if (d.name == "Coordinates") continue;
    const bool vector = d.dims.size() == 2 && d.dims[1] == 3;
    out << indent << "  <Attribute Name=\"" << d.name << "\" AttributeType=\""
        << (vector ? "Vector" : "Scalar") << "\" Center=\"Node\">\n";
    data_item(d);
    out << indent << "  </Attribute>\n";
  }
  out << indent << "</Grid>\n";
  return out.str();
}

std::string xdmf_document(const std::string& body) {
  return "<?xml version=\"1.0\" ?>\n<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
         "<Xdmf xmlns:xi=\"http://www.w3.org/2003/XInclude\" Version=\"2.2\">\n<Domain>\n" +
         body + "</Domain>\n</Xdmf>\n";
}

XdmfGrid describe_snapshot_for_xdmf(const fs::path& snapshot) {
  File f(snapshot);
  f.open();
  return describe_for_xdmf(f);
}

// A snapshot as an XDMF file refers to it: by a path relative to the XDMF file.
std::string reference_from(const fs::path& xdmf, const fs::path& snapshot) {
  const fs::path folder = xdmf.parent_path().empty() ? fs::path(".") : xdmf.parent_path();
  const fs::path relative = fs::relative(snapshot, folder);
  return relative.empty() ? snapshot.string() : relative.string();
}

// Temporary name and rename, as for snapshots.
void write_text_atomically(const fs::path& path, const std::string& text) {
  write_file_atomically(path, text, "XDMF file");
}

// ---------------------------------------------------------------- initial conditions

// A dataset of an initial-conditions file, whatever its stored type and
// shape, converted to T; dims are its extents (rank 1 or 2).
template <typename T>
struct AnyDataset {
  std::string name;
  std::vector<hsize_t> dims;
  std::vector<T> values;  // row-major
};

// The first of `names` that PartType0 has, or nullopt.
std::optional<std::string> first_present(const File& f, hid_t group,
                                         std::initializer_list<const char*> names) {
  for (const char* name : names)
    if (f.has_link(group, name)) return std::string(name);
  return std::nullopt;
}

template <typename T>
AnyDataset<T> read_any_dataset(const File& f, hid_t group, const std::string& name) {
  const std::string full = "PartType0/" + name;
  AnyDataset<T> d;
  d.name = full;
  Hid dataset =
      f.check(H5Dopen2(group, name.c_str(), H5P_DEFAULT), H5Dclose, "cannot open dataset " + full);
  Hid space = f.check(H5Dget_space(dataset.get()), H5Sclose, "cannot read dataset " + full);
  Hid type = f.check(H5Dget_type(dataset.get()), H5Tclose, "cannot read dataset " + full);
  const H5T_class_t type_class = H5Tget_class(type.get());
  if (type_class != H5T_FLOAT && type_class != H5T_INTEGER)
    f.fail("dataset " + full + " is not numeric");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1 || rank > 2)
    f.fail("dataset " + full + " has rank " + std::to_string(rank) + ", not 1 or 2");
  d.dims.resize(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), d.dims.data(), nullptr);
  hsize_t total = 1;
  for (const hsize_t n : d.dims) total *= n;
  d.values.resize(static_cast<std::size_t>(total));
  if (total > 0)
    f.check(H5Dread(dataset.get(), H5Types<T>::memory(), H5S_ALL, H5S_ALL, H5P_DEFAULT,
                    d.values.data()),
            "cannot read dataset " + full);
  return d;
}

std::string shape_text(const std::vector<hsize_t>& dims) {
  std::string text = "(";
  for (std::size_t k = 0; k < dims.size(); ++k) {
    if (k > 0) text += ", ";
    text += std::to_string(dims[k]);
  }
  return text + (dims.size() == 1 ? ",)" : ")");
}

// Checks a per-particle dataset: n rows, and for vectors 3 columns (SWIFT)
// or D; returns the column count (1 for scalars).
template <int D, typename T>
hsize_t check_rows(const File& f, const AnyDataset<T>& d, hsize_t n, bool vector) {
  const bool rows_ok = !d.dims.empty() && d.dims[0] == n;
  if (vector) {
    if (!rows_ok || d.dims.size() != 2 || (d.dims[1] != 3 && d.dims[1] != static_cast<hsize_t>(D)))
      f.fail(d.name + " has the shape " + shape_text(d.dims) + "; expected (" + std::to_string(n) +
             ", 3)" + (D < 3 ? " or (" + std::to_string(n) + ", " + std::to_string(D) + ")" : ""));
    return d.dims[1];
  }
  if (!rows_ok || !(d.dims.size() == 1 || (d.dims.size() == 2 && d.dims[1] == 1)))
    f.fail(d.name + " has the shape " + shape_text(d.dims) + "; expected (" + std::to_string(n) +
           ",), one value per particle");
  return 1;
}

[[noreturn]] void fail_row(const File& f, const std::string& dataset, hsize_t row,
                           const std::string& value, const std::string& rule) {
  f.fail(dataset + " row " + std::to_string(row) + " is " + value + "; " + rule);
}

// A header value given as one number or an array; nullopt if absent.
std::optional<std::vector<double>> header_values(const File& f, hid_t header,
                                                 const std::string& name) {
  if (H5Aexists(header, name.c_str()) <= 0) return std::nullopt;
  Hid attribute = f.open_attribute(header, "Header", name);
  Hid space = f.check(H5Aget_space(attribute.get()), H5Sclose, "cannot read Header/" + name);
  const hssize_t count = H5Sget_simple_extent_npoints(space.get());
  return f.read_attribute<double>(header, "Header", name, count);
}

}  // namespace

fs::path snapshot_temporary_path(const fs::path& path) {
  return temporary_path(path);
}

template <int D>
void write_snapshot(const fs::path& path, const Particles<D>& p, const Domain<D>& domain,
                    const SnapshotInfo& info) {
  silence_hdf5();
  File f(path);
  if (path.filename().empty()) f.fail("the path names no file");
  const fs::path folder = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) f.fail("folder '" + folder.string() + "' does not exist");
  for (const Field<D>& field : field_table<D>()) {
    const Eigen::Index count = particle_count(p, field.member);
    if (count != p.size() && !(field.optional && count == 0))
      f.fail(std::string("cannot write field ") + field.name + ": it has " + std::to_string(count) +
             " entries for " + std::to_string(p.size()) + " particles");
  }

  f.create();
  write_contents(f, p, domain, info, p.size());
  const std::vector<char> image = f.image_and_close();
  write_file_atomically(path, std::string_view(image.data(), image.size()), "snapshot");
  write_snapshot_xdmf(path);
}

template <int D>
void write_snapshot_collective(const fs::path& temporary, const Particles<D>& slice,
                               std::int64_t offset, std::int64_t total, const Domain<D>& domain,
                               const SnapshotInfo& info) {
#ifdef SPH_WITH_MPI
  silence_hdf5();
  File f(temporary);
  for (const Field<D>& field : field_table<D>()) {
    const Eigen::Index count = particle_count(slice, field.member);
    if (count != slice.size() && !(field.optional && count == 0))
      f.fail(std::string("cannot write field ") + field.name + ": it has " + std::to_string(count) +
             " entries for " + std::to_string(slice.size()) + " particles");
  }
  f.create_collective(offset, total);
  write_contents(f, slice, domain, info, total);
  f.close();
#else
  (void)temporary, (void)slice, (void)offset, (void)total, (void)domain, (void)info;
  throw std::logic_error("a collective snapshot needs the MPI build (SPH_MPI=ON)");
#endif
}

void publish_collective_snapshot(const fs::path& temporary, const fs::path& path) {
  std::error_code ec;
  fs::rename(temporary, path, ec);
  if (ec) {
    fs::remove(temporary, ec);
    throw std::runtime_error("snapshot '" + path.string() + "': cannot rename " +
                             temporary.string() + " to it: " + ec.message());
  }
  write_snapshot_xdmf(path);
}

fs::path snapshot_xdmf_path(const fs::path& snapshot) {
  fs::path xdmf = snapshot;
  return xdmf.replace_extension(".xmf");
}

void write_snapshot_xdmf(const fs::path& snapshot) {
  silence_hdf5();
  const fs::path xdmf = snapshot_xdmf_path(snapshot);
  const XdmfGrid grid = describe_snapshot_for_xdmf(snapshot);
  write_text_atomically(xdmf,
                        xdmf_document(xdmf_grid_xml(reference_from(xdmf, snapshot), grid, "")));
}

void write_xdmf_series(const fs::path& series, const std::vector<fs::path>& snapshots) {
  silence_hdf5();
  std::string grids;
  for (const fs::path& snapshot : snapshots)
    grids +=
        xdmf_grid_xml(reference_from(series, snapshot), describe_snapshot_for_xdmf(snapshot), "  ");
  write_text_atomically(series, xdmf_document("<Grid Name=\"Snapshots\" GridType=\"Collection\" "
                                              "CollectionType=\"Temporal\">\n" +
                                              grids + "</Grid>\n"));
}

int snapshot_dimension(const fs::path& path) {
  silence_hdf5();
  File f(path);
  f.open();
  return read_dimension(f);
}

template <int D>
Snapshot<D> read_snapshot(const fs::path& path) {
  silence_hdf5();
  File f(path);
  f.open();
  const int dimension = read_dimension(f);
  if (dimension != D)
    f.fail("dimension mismatch: Header/Dimension is " + std::to_string(dimension) + " but a " +
           std::to_string(D) + "D snapshot was asked for");

  Snapshot<D> s;
  std::int64_t n = 0;
  {
    Hid g = f.open_group("Header");
    const hid_t h = g.get();
    const auto lower = f.read_attribute<double>(h, "Header", "BoxLower", 3);
    const auto upper = f.read_attribute<double>(h, "Header", "BoxUpper", 3);
    const auto boundary = f.read_attribute<int>(h, "Header", "Boundary", 3);
    for (int k = 0; k < D; ++k) {
      s.domain.lower[k] = lower[k];
      s.domain.upper[k] = upper[k];
      if (boundary[k] != 0 && boundary[k] != 1)
        f.fail("Header/Boundary[" + std::to_string(k) + "] is " + std::to_string(boundary[k]) +
               ", not 0 (periodic) or 1 (open)");
      s.domain.boundary[k] = boundary[k] == 0 ? Boundary::periodic : Boundary::open;
    }
    s.info.time = f.read_scalar<double>(h, "Header", "Time");
    s.info.step = f.read_scalar<std::int64_t>(h, "Header", "Step");
    // A NaN time used to restart "fine" and stamp NaN on every later snapshot.
    if (!std::isfinite(s.info.time) || s.info.time < 0.0)
      f.fail("Header/Time is " + number_text(s.info.time) + "; it must be a finite time >= 0");
    if (s.info.step < 0) f.fail("Header/Step is " + std::to_string(s.info.step) + ", below 0");
    for (int k = 0; k < D; ++k)
      if (!std::isfinite(lower[k]) || !std::isfinite(upper[k]) || !(lower[k] < upper[k]))
        f.fail("Header/BoxLower and BoxUpper do not make a box on axis " + std::to_string(k));
    s.info.scene_name = f.read_string(h, "Header", "Scene");
    n = f.read_attribute<std::int64_t>(h, "Header", "NumPart_ThisFile", 6).front();
    if (n < 0) f.fail("Header/NumPart_ThisFile[0] is negative");
  }
  // Snapshots written before each reader got its own smoothing length held
  // ours in SmoothingLengths and our eta in "Kernel eta"; they still read.
  bool earlier_layout = false;
  {
    Hid g = f.open_group("HydroScheme");
    const hid_t h = g.get();
    earlier_layout = H5Aexists(h, "Code kernel eta") <= 0;
    s.info.kernel_name = f.read_string(h, "HydroScheme", "Kernel function");
    s.info.kernel_support = f.read_scalar<double>(h, "HydroScheme", "Kernel support factor H");
    if (!earlier_layout)
      s.info.kernel_standard_deviation =
          f.read_scalar<double>(h, "HydroScheme", "Kernel standard deviation / h");
    s.info.eta =
        f.read_scalar<double>(h, "HydroScheme", earlier_layout ? "Kernel eta" : "Code kernel eta");
    s.info.gamma = f.read_scalar<double>(h, "HydroScheme", "Adiabatic index");
  }
  {
    Hid g = f.open_group("Parameters");
    s.info.scene_toml = f.read_string(g.get(), "Parameters", "scene_toml");
    for (const std::string& key : f.attribute_names(g.get(), "Parameters"))
      if (key != "scene_toml")
        s.info.parameters.emplace_back(key, f.read_string(g.get(), "Parameters", key));
  }
  {
    Hid g = f.open_group("RunSummary");
    for (const std::string& key : f.attribute_names(g.get(), "RunSummary"))
      s.info.run_summary.emplace_back(key, f.read_scalar<double>(g.get(), "RunSummary", key));
  }
  {
    Hid g = f.open_group("PartType0");
    Particles<D>& p = s.particles;
    p.resize(n);
    const auto rows = static_cast<hsize_t>(n);
    for (const Field<D>& field : field_table<D>()) {
      if (field.reader_scale != nullptr) continue;  // a copy for readers; the exact value is read
      if (field.optional && H5Lexists(g.get(), field.name, H5P_DEFAULT) <= 0) continue;
      const char* name =
          earlier_layout && field.earlier_name != nullptr ? field.earlier_name : field.name;
      std::visit(
          [&](auto member) {
            auto& a = p.*member;
            using Array = std::decay_t<decltype(a)>;
            if constexpr (!std::is_same_v<Array, VecArray<D>>) a.resize(n);
            if constexpr (std::is_same_v<Array, VecArray<D>>) {
              Eigen::Matrix<double, 3, Eigen::Dynamic> full(3, n);
              f.read_dataset(g.get(), "PartType0", name, full.data(), rows, 3);
              a = full.template topRows<D>();
            } else {
              f.read_dataset(g.get(), "PartType0", name, a.data(), rows, 1);
            }
          },
          field.member);
    }
  }
  return s;
}

std::int64_t initial_conditions_particle_count(const fs::path& path) {
  silence_hdf5();
  try {
    File f(path, "initial conditions", true);
    f.open();
    if (!f.has_link(f.id(), "PartType0")) return 0;
    Hid g = f.open_group("PartType0");
    if (!f.has_link(g.get(), "Coordinates")) return 0;
    Hid dataset = f.check(H5Dopen2(g.get(), "Coordinates", H5P_DEFAULT), H5Dclose,
                          "cannot open PartType0/Coordinates");
    Hid space = f.check(H5Dget_space(dataset.get()), H5Sclose, "cannot read its shape");
    std::array<hsize_t, 2> dims{0, 0};
    if (H5Sget_simple_extent_ndims(space.get()) < 1 || H5Sget_simple_extent_ndims(space.get()) > 2)
      return 0;
    H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
    return static_cast<std::int64_t>(dims[0]);
  } catch (const std::exception&) {
    H5Eclear2(H5E_DEFAULT);
    return 0;
  }
}

template <int D>
InitialConditions<D> read_initial_conditions(const fs::path& path, double swift_h_per_h) {
  silence_hdf5();
  File f(path, "initial conditions", true);
  f.open();
  InitialConditions<D> ic;
  {
    if (!f.has_link(f.id(), "Header")) f.fail("missing group Header");
    Hid g = f.open_group("Header");
    const hid_t h = g.get();
    const auto dimension = header_values(f, h, "Dimension");
    if (!dimension || dimension->size() != 1)
      f.fail("Header/Dimension is missing or not one number; it must be " + std::to_string(D) +
             ", the scene's problem.dimension");
    if (dimension->front() != D)
      f.fail("Header/Dimension is " + number_text(dimension->front()) +
             " but the scene's problem.dimension is " + std::to_string(D) +
             "; set problem.dimension = " + number_text(dimension->front()));
    const auto box = header_values(f, h, "BoxSize");
    if (!box || box->empty())
      f.fail(
          "Header/BoxSize is missing; it must be the box's edge length, one number or one "
          "per axis");
    // One number is a cube (GADGET); SWIFT writes three (or one in 1D).
    if (box->size() != 1 && box->size() < static_cast<std::size_t>(D))
      f.fail("Header/BoxSize has " + std::to_string(box->size()) + " values; it needs 1 or " +
             std::to_string(D));
    const auto lower = header_values(f, h, "BoxLower");
    for (int k = 0; k < D; ++k) {
      const double size = box->size() == 1 ? box->front() : (*box)[static_cast<std::size_t>(k)];
      if (!(size > 0) || !std::isfinite(size))
        f.fail("Header/BoxSize[" + std::to_string(k) + "] is " + number_text(size) +
               "; it must be positive and finite");
      ic.lower[k] = lower && lower->size() > static_cast<std::size_t>(k) ? (*lower)[k] : 0.0;
      ic.upper[k] = ic.lower[k] + size;
    }
  }
  if (!f.has_link(f.id(), "PartType0")) f.fail("missing group PartType0 (the gas particles)");
  Hid g = f.open_group("PartType0");
  const hid_t part = g.get();
  const auto need = [&](std::initializer_list<const char*> names, const char* what) {
    const auto name = first_present(f, part, names);
    if (!name)
      f.fail(std::string("missing dataset PartType0/") + *names.begin() + " (" + what + ")");
    return *name;
  };
  const auto coordinates = read_any_dataset<double>(f, part, need({"Coordinates"}, "positions"));
  if (coordinates.dims.empty()) f.fail("PartType0/Coordinates is empty");
  const hsize_t n = coordinates.dims[0];
  {
    Hid header = f.open_group("Header");
    if (const auto count = header_values(f, header.get(), "NumPart_ThisFile"))
      if (!count->empty() && count->front() != static_cast<double>(n))
        f.fail("Header/NumPart_ThisFile[0] is " + number_text(count->front()) +
               " but PartType0/Coordinates has " + std::to_string(n) + " rows");
  }
  const auto velocities = read_any_dataset<double>(f, part, need({"Velocities"}, "velocities"));
  const auto masses = read_any_dataset<double>(f, part, need({"Masses"}, "particle masses"));
  const auto energies = read_any_dataset<double>(
      f, part, need({"InternalEnergy", "InternalEnergies"}, "specific internal energies"));
  const hsize_t position_columns = check_rows<D>(f, coordinates, n, true);
  const hsize_t velocity_columns = check_rows<D>(f, velocities, n, true);
  check_rows<D>(f, masses, n, false);
  check_rows<D>(f, energies, n, false);

  Particles<D>& p = ic.particles;
  p.resize(static_cast<Eigen::Index>(n));
  for (hsize_t i = 0; i < n; ++i) {
    const auto index = static_cast<Eigen::Index>(i);
    for (int k = 0; k < D; ++k) {
      const double x = coordinates.values[i * position_columns + static_cast<hsize_t>(k)];
      const double v = velocities.values[i * velocity_columns + static_cast<hsize_t>(k)];
      if (!std::isfinite(x))
        fail_row(f, coordinates.name, i, number_text(x), "positions must be finite");
      // Inside the box: [lower, upper), the upper face being the lower one's periodic image.
      if (x < ic.lower[k] || x >= ic.upper[k])
        fail_row(f, coordinates.name, i,
                 "at " + std::string("xyz").substr(static_cast<std::size_t>(k), 1) + " = " +
                     number_text(x),
                 "positions must lie in the box [" + number_text(ic.lower[k]) + ", " +
                     number_text(ic.upper[k]) + ") given by Header/BoxSize");
      if (!std::isfinite(v))
        fail_row(f, velocities.name, i, number_text(v), "velocities must be finite");
      p.position(k, index) = x;
      p.velocity(k, index) = v;
    }
    const double m = masses.values[i], u = energies.values[i];
    if (!(m > 0) || !std::isfinite(m))
      fail_row(f, masses.name, i, number_text(m), "masses must be positive and finite");
    if (!(u > 0) || !std::isfinite(u))
      fail_row(f, energies.name, i, number_text(u),
               "specific internal energies must be positive and finite");
    p.mass[index] = m;
    p.internal_energy[index] = u;
  }

  // Smoothing lengths: this code's own h exactly if the file is one of our
  // snapshots, else SWIFT's h (SWIFT's ICs and snapshots), converted.
  if (const auto own = first_present(f, part, {"CodeSmoothingLengths"})) {
    const auto h = read_any_dataset<double>(f, part, *own);
    check_rows<D>(f, h, n, false);
    for (hsize_t i = 0; i < n; ++i) p.smoothing_length[static_cast<Eigen::Index>(i)] = h.values[i];
    ic.has_smoothing_length = true;
  } else if (const auto swift = first_present(f, part, {"SmoothingLength", "SmoothingLengths"})) {
    const auto h = read_any_dataset<double>(f, part, *swift);
    check_rows<D>(f, h, n, false);
    for (hsize_t i = 0; i < n; ++i)
      p.smoothing_length[static_cast<Eigen::Index>(i)] = h.values[i] / swift_h_per_h;
    ic.has_smoothing_length = true;
  }
  if (ic.has_smoothing_length)
    for (Eigen::Index i = 0; i < p.size(); ++i)
      if (!(p.smoothing_length[i] > 0) || !std::isfinite(p.smoothing_length[i]))
        fail_row(f, "PartType0/SmoothingLength", static_cast<hsize_t>(i),
                 number_text(p.smoothing_length[i]),
                 "smoothing lengths must be positive and finite");

  if (const auto ids_name = first_present(f, part, {"ParticleIDs"})) {
    const auto ids = read_any_dataset<std::int64_t>(f, part, *ids_name);
    check_rows<D>(f, ids, n, false);
    std::vector<std::pair<std::int64_t, hsize_t>> sorted;
    sorted.reserve(static_cast<std::size_t>(n));
    for (hsize_t i = 0; i < n; ++i) sorted.emplace_back(ids.values[i], i);
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t k = 1; k < sorted.size(); ++k)
      if (sorted[k].first == sorted[k - 1].first)
        fail_row(f, ids.name, std::max(sorted[k].second, sorted[k - 1].second),
                 std::to_string(sorted[k].first),
                 "particle IDs must be unique, and row " +
                     std::to_string(std::min(sorted[k].second, sorted[k - 1].second)) +
                     " has the same");
    for (hsize_t i = 0; i < n; ++i) p.id[static_cast<Eigen::Index>(i)] = ids.values[i];
  } else {
    for (Eigen::Index i = 0; i < p.size(); ++i) p.id[i] = i;
  }
  return ic;
}

#define SPH_INSTANTIATE_SNAPSHOT(D)                                                              \
  template void write_snapshot<D>(const fs::path&, const Particles<D>&, const Domain<D>&,        \
                                  const SnapshotInfo&);                                          \
  template Snapshot<D> read_snapshot<D>(const fs::path&);                                        \
  template InitialConditions<D> read_initial_conditions<D>(const fs::path&, double);             \
  template void write_snapshot_collective<D>(const fs::path&, const Particles<D>&, std::int64_t, \
                                             std::int64_t, const Domain<D>&, const SnapshotInfo&);
SPH_INSTANTIATE_SNAPSHOT(1)
SPH_INSTANTIATE_SNAPSHOT(2)
SPH_INSTANTIATE_SNAPSHOT(3)
#undef SPH_INSTANTIATE_SNAPSHOT

}  // namespace sph
