// The `sph` command line: run named scenes, compare snapshots with exact
// solutions, list scenes and kernels. Parsing is CLI11's; every command
// returns 0 on success, 2 for bad input (scene, arguments), 1 for a run that
// failed (non-physical state, unreadable snapshot).
#include <omp.h>

#include <cstdint>
#include <cstdlib>  // defines __GLIBC__ on glibc
#include <limits>

#ifdef __GLIBC__
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>
#endif

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "sph/config.hpp"
#include "sph/density.hpp"
#include "sph/interpolate.hpp"
#include "sph/json.hpp"
#include "sph/kernel.hpp"
#include "sph/neighbours.hpp"
#include "sph/parallel/communicator.hpp"
#include "sph/problems.hpp"
#include "sph/provenance.hpp"
#include "sph/registry.hpp"
#include "sph/scene.hpp"
#include "sph/simulation.hpp"
#include "sph/snapshot.hpp"

namespace fs = std::filesystem;

namespace {

using sph::json_number;
using sph::json_string;

// eta = 0: each kernel's default for its dimension (Kernel::default_eta).
int command_kernels(const std::string& format, double eta_asked) {
  auto eta_for = [&](const std::string& name, int d) {
    return eta_asked > 0.0 ? eta_asked : sph::Kernel::default_eta(name, d);
  };
  if (format == "json") {
    std::cout << "[\n";
    bool first = true;
    for (const auto& name : sph::names_of(sph::kernel_entries())) {
      for (int d = 1; d <= 3; ++d) {
        const sph::Kernel k = sph::Kernel::from_name(name, d);
        const double eta = eta_for(name, d);
        std::cout << (first ? "" : ",\n") << "  {\"name\": " << json_string(name)
                  << ", \"dimension\": " << d << ", \"support\": " << json_number(k.support())
                  << ", \"normalisation\": " << json_number(k.normalisation())
                  << ", \"standard_deviation\": " << json_number(k.standard_deviation())
                  << ", \"default_eta\": " << json_number(sph::Kernel::default_eta(name, d))
                  << ", \"eta\": " << json_number(eta)
                  << ", \"neighbours\": " << json_number(k.neighbour_number(eta)) << "}";
        first = false;
      }
    }
    std::cout << "\n]\n";
    return 0;
  }
  std::cout << "Kernels W(r,h) = sigma/h^D w(r/h), support H*h; neighbours for eta = ";
  if (eta_asked > 0.0)
    std::cout << eta_asked << "\n\n";
  else
    std::cout << "each kernel's default for the dimension (a scene without kernel.eta gets it)\n\n";
  std::cout << std::left << std::setw(16) << "name" << std::right << std::setw(4) << "D"
            << std::setw(8) << "H" << std::setw(22) << "sigma" << std::setw(14) << "std.dev/h"
            << std::setw(8) << "eta" << std::setw(12) << "neighbours"
            << "\n";
  for (const auto& name : sph::names_of(sph::kernel_entries())) {
    for (int d = 1; d <= 3; ++d) {
      const sph::Kernel k = sph::Kernel::from_name(name, d);
      const double eta = eta_for(name, d);
      std::cout << std::left << std::setw(16) << name << std::right << std::setw(4) << d
                << std::setw(8) << k.support() << std::setw(22) << std::setprecision(15)
                << k.normalisation() << std::setw(14) << std::setprecision(6)
                << k.standard_deviation() << std::setw(8) << std::setprecision(4) << eta
                << std::setw(12) << std::setprecision(4) << k.neighbour_number(eta) << "\n";
    }
  }
  return 0;
}

int command_list() {
  std::vector<fs::path> files;
  const fs::path dir = sph::problems_directory();
  if (fs::is_directory(dir))
    for (const auto& entry : fs::directory_iterator(dir))
      if (entry.path().extension() == ".toml") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  std::cout << "Scenes in " << dir.string() << ":\n";
  for (const auto& file : files) {
    std::string description;
    try {
      const sph::Scene scene = sph::load_scene(file);
      description = scene.config.string("problem.description");
      if (description.empty()) description = scene.generator;
    } catch (const std::exception& e) {
      description = std::string("(invalid: ") + e.what() + ")";
    }
    std::cout << "  " << std::left << std::setw(14) << file.stem().string() << description << "\n";
  }
  // What a scene can choose from: the registry (src/registry.cpp).
  auto section = [](const char* title, const char* key, const auto& entries) {
    std::cout << "\n" << title << " (" << key << "):\n";
    for (const auto& e : entries)
      std::cout << "  " << std::left << std::setw(26) << e.name << e.description << "\n";
  };
  section("Problem generators", "problem.generator", sph::problem_generators());
  section("Kernels", "kernel.name", sph::kernel_entries());
  section("Integrators", "integrator.name", sph::integrator_entries());
  section("Equations of state", "eos.name", sph::equation_of_state_entries());
  section("Effects", "effects.enabled", sph::effect_entries());
  return 0;
}

void print_comparison(const sph::Comparison& c) {
  std::cout << "Error against the exact solution (" << c.region << "):\n";
  for (const auto& m : c.metrics)
    std::cout << "  " << std::left << std::setw(28) << m.name << std::right << std::setw(14)
              << std::setprecision(6) << m.value << "   " << m.description << "\n";
}

int command_run(const std::string& scene_arg, const std::vector<std::string>& sets, std::string out,
                bool overwrite, bool dry_run, bool quiet, const std::string& restart,
                double log_interval) {
  const fs::path file = sph::find_scene_file(scene_arg);
  const sph::Scene scene = sph::load_scene(file, sets);
  if (dry_run) {
    // The generator's own checks (e.g. a resolution that cannot give exact
    // densities) belong to validation too: build the initial state once.
    sph::validate_initial_state(scene);
    std::cout << "# Resolved scene '" << scene.name << "' from " << file.string() << "\n"
              << scene.config.to_toml() << "\n";
    return 0;
  }
  sph::RunOptions options;
  options.out_dir = out.empty() ? fs::path("output") / scene.name : fs::path(out);
  options.overwrite = overwrite;
  options.quiet = quiet;
  options.heartbeat_seconds = log_interval;
  if (!restart.empty()) options.restart = fs::path(restart);
  const sph::RunResult r = sph::run_scene(scene, options);
  if (!sph::Communicator::world().root()) return 0;  // rank 0 reports for all
  std::cout << "Scene '" << scene.name << "': " << r.particles << " particles, " << scene.dimension
            << "D, " << r.steps << " steps to t = " << r.end_time << "\n";
  std::cout << "Wall time " << std::setprecision(4) << r.wall_seconds << " s";
  for (const auto& [name, value] : r.counters) std::cout << ", " << name << " " << value;
  std::cout << "\n";
  std::cout << "Conservation: total energy " << std::setprecision(3) << r.energy_error
            << " relative, momentum " << r.momentum_error << " relative\n";
  if (r.comparison) print_comparison(*r.comparison);
  std::cout << "Output in " << options.out_dir.string() << " (" << r.snapshots.size()
            << " snapshots, statistics.csv, summary.json)\n";
  return 0;
}

int command_compare(const std::string& snapshot, const std::string& format,
                    const std::string& profile, int samples) {
  std::optional<fs::path> profile_path;
  if (!profile.empty()) profile_path = fs::path(profile);
  const sph::SnapshotComparison c = sph::compare_snapshot(snapshot, profile_path, samples);
  if (format == "json") {
    std::cout << "{\"snapshot\": " << json_string(snapshot)
              << ", \"scene\": " << json_string(c.scene_name)
              << ", \"generator\": " << json_string(c.generator)
              << ", \"dimension\": " << c.dimension << ", \"time\": " << json_number(c.time)
              << ", \"particles\": " << c.particles
              << ", \"exact_solution\": " << (c.comparison ? "true" : "false");
    if (c.comparison) {
      std::cout << ", \"region\": " << json_string(c.comparison->region) << ", \"errors\": {";
      for (std::size_t k = 0; k < c.comparison->metrics.size(); ++k)
        std::cout << (k ? ", " : "") << json_string(c.comparison->metrics[k].name) << ": "
                  << json_number(c.comparison->metrics[k].value);
      std::cout << "}";
    }
    std::cout << "}\n";
  } else {
    std::cout << snapshot << ": scene '" << c.scene_name << "' (" << c.generator << ", "
              << c.dimension << "D, " << c.particles << " particles) at t = " << c.time << "\n";
    if (c.comparison) print_comparison(*c.comparison);
  }
  if (!c.comparison) {
    std::cerr << "problem '" << c.generator << "' has no exact solution to compare with\n";
    return 3;
  }
  return 0;
}

template <int D>
sph::PixelMap map_of(const fs::path& snapshot, const std::string& field, int pixels, double z,
                     double& time) {
  const sph::Snapshot<D> snap = sph::read_snapshot<D>(snapshot);
  time = snap.info.time;
  const sph::Kernel kernel = sph::Kernel::from_name(snap.info.kernel_name, D);
  return sph::interpolate_map<D>(snap.particles, snap.domain, kernel, field, pixels, z);
}

// A text grid: one '#' line of key=value pairs, then ny rows of nx values
// (row 0 at the lowest y), which numpy.loadtxt reads as it is.
// Whether two snapshots hold the same particles bit for bit (every field the
// snapshot stores), and the time and step; the code and run records may
// differ. For checking that a run is reproducible: on other thread or rank
// counts, or after a restart.
template <int D>
int diff_snapshots(const fs::path& a_path, const fs::path& b_path) {
  sph::Snapshot<D> a = sph::read_snapshot<D>(a_path), b = sph::read_snapshot<D>(b_path);
  auto differ = [&](const std::string& what) {
    std::cout << a_path.string() << " and " << b_path.string() << " differ: " << what << "\n";
    return 1;
  };
  if (a.particles.size() != b.particles.size()) return differ("particle count");
  const auto& names = sph::Particles<D>::field_names;
  std::vector<std::string> found;
  if (a.info.time != b.info.time) found.push_back("time");
  if (a.info.step != b.info.step) found.push_back("step");
  std::size_t f = 0;
  a.particles.for_each_field([&](auto& field) {
    const std::size_t index = f++;
    std::size_t g = 0;
    b.particles.for_each_field([&](auto& other) {
      if (g++ != index) return;
      if constexpr (std::is_same_v<std::decay_t<decltype(field)>, std::decay_t<decltype(other)>>) {
        const bool same =
            field.size() == other.size() &&
            std::memcmp(field.data(), other.data(),
                        sizeof(*field.data()) * static_cast<std::size_t>(field.size())) == 0;
        if (!same) found.push_back(names[index]);
      }
    });
  });
  if (!found.empty()) {
    std::string list;
    for (const auto& name : found) list += (list.empty() ? "" : ", ") + name;
    return differ(list);
  }
  std::cout << a_path.string() << " and " << b_path.string() << ": the same " << a.particles.size()
            << " particles, bit for bit, at t = " << a.info.time << "\n";
  return 0;
}

int command_diff(const std::string& a, const std::string& b) {
  const int d = sph::snapshot_dimension(a);
  if (sph::snapshot_dimension(b) != d)
    throw std::runtime_error(a + " is " + std::to_string(d) + "D but " + b + " is " +
                             std::to_string(sph::snapshot_dimension(b)) + "D");
  if (d == 1) return diff_snapshots<1>(a, b);
  if (d == 2) return diff_snapshots<2>(a, b);
  return diff_snapshots<3>(a, b);
}

// A relaxed glass of per_axis^D particles in the periodic unit box, written
// as a snapshot (an initial-conditions file for problem.generator = "file"):
// unit total mass, at rest, u = 1, with the density and h of `kernel_name`
// at `eta` (0: its default), so a run with that kernel starts converged.
template <int D>
int write_glass(int per_axis, long seed, int max_steps, const std::string& kernel_name, double eta,
                const fs::path& out) {
  const sph::Kernel kernel = sph::Kernel::from_name(kernel_name, D);
  if (eta <= 0.0) eta = sph::Kernel::default_eta(kernel_name, D);
  sph::GlassSettings settings;
  settings.max_steps = max_steps;
  const sph::Glass<D> glass =
      sph::relaxed_glass<D>(per_axis, static_cast<std::uint64_t>(seed), settings);
  sph::Domain<D> domain;
  domain.lower.setZero();
  domain.upper.setOnes();
  sph::Particles<D> p;
  p.resize(glass.positions.cols());
  p.position = glass.positions;
  const double n = static_cast<double>(p.size());
  p.mass.setConstant(1.0 / n);
  p.internal_energy.setOnes();
  p.smoothing_length.setConstant(eta * std::pow(1.0 / n, 1.0 / D));
  for (Eigen::Index i = 0; i < p.size(); ++i) p.id[i] = i;
  sph::DensitySettings density;
  density.eta = eta;
  sph::CellList<D> cells;
  sph::compute_density(p, domain, kernel, density, cells);
  sph::SnapshotInfo info;
  info.scene_name = "glass";
  info.kernel_name = kernel.name();
  info.kernel_support = kernel.support();
  info.kernel_standard_deviation = kernel.standard_deviation();
  info.eta = eta;
  info.run_summary = {{"glass_relaxation_steps", glass.steps},
                      {"glass_initial_density_scatter", glass.initial_scatter},
                      {"glass_relaxed_density_scatter", glass.scatter}};
  sph::write_snapshot<D>(out, p, domain, info);
  const double scatter = sph::density_scatter(p);
  std::cout << "Glass: " << p.size() << " particles in the periodic unit box, " << glass.steps
            << " relaxation steps; density scatter (rms of rho/mean - 1) " << glass.scatter
            << " (Wendland C4, relaxed; the start " << glass.initial_scatter << "), " << scatter
            << " with " << kernel.name() << " at eta " << eta << "\nWrote " << out.string() << "\n";
  return 0;
}

int command_glass(int dimension, int per_axis, long seed, int max_steps,
                  const std::string& kernel_name, double eta, const std::string& out) {
  if (dimension < 2 || dimension > 3)
    throw sph::ConfigError("--dimension " + std::to_string(dimension) +
                           ": a glass is 2D or 3D (in 1D every glass is the uniform lattice)");
  if (per_axis < 4)
    throw sph::ConfigError("--per-axis " + std::to_string(per_axis) +
                           " is too few: give at least 4 particles per axis");
  try {
    sph::Kernel::from_name(kernel_name, dimension);
  } catch (const std::invalid_argument& e) {
    throw sph::ConfigError(std::string("--kernel: ") + e.what());
  }
  if (fs::exists(out)) throw sph::ConfigError(out + " exists; choose another --out");
  return dimension == 2 ? write_glass<2>(per_axis, seed, max_steps, kernel_name, eta, out)
                        : write_glass<3>(per_axis, seed, max_steps, kernel_name, eta, out);
}

int command_map(const std::string& snapshot, const std::string& field, int pixels, double z,
                const std::string& out) {
  if (!fs::is_regular_file(snapshot))
    throw sph::ConfigError("snapshot '" + snapshot + "' does not exist");
  const int d = sph::snapshot_dimension(snapshot);
  double time = 0;
  const sph::PixelMap map = d == 2   ? map_of<2>(snapshot, field, pixels, z, time)
                            : d == 3 ? map_of<3>(snapshot, field, pixels, z, time)
                                     : map_of<1>(snapshot, field, pixels, z, time);
  std::ofstream file(out);
  file << std::setprecision(17) << "# field=" << map.field << " dimension=" << d << " time=" << time
       << " nx=" << map.nx << " ny=" << map.ny << " x0=" << map.x0 << " x1=" << map.x1
       << " y0=" << map.y0 << " y1=" << map.y1 << " z=" << map.slice_z << "\n"
       << std::setprecision(9);
  for (int iy = 0; iy < map.ny; ++iy)
    for (int ix = 0; ix < map.nx; ++ix)
      file << map.values[static_cast<std::size_t>(iy) * map.nx + ix]
           << (ix + 1 < map.nx ? ' ' : '\n');
  if (!file.flush()) throw std::runtime_error("cannot write " + out);
  return 0;
}

// Each pass allocates and frees arrays of N values. glibc would hand the
// larger ones back to the system (blocks over its mmap threshold, and the
// heap's free top), and every pass would then page-fault them in again; kept
// in the heap, a short 3D tube runs 0.95x the wall time. The heap is also
// reserved 1 GiB ahead and marked for transparent huge pages (where the
// system offers them on request, as Debian's default `madvise` does): the
// pair loops gather from a dozen arrays of N values, which in 4 KiB pages
// miss the TLB, and each first touch is a page fault instead of one per
// 2 MiB (a short 3D tube 0.8x again). Nothing is touched until used, and
// results do not change.
void tune_memory() {
#ifdef __GLIBC__
  constexpr std::size_t kReserve = std::size_t{1} << 30;
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // the largest glibc allows
  mallopt(M_TRIM_THRESHOLD, std::numeric_limits<int>::max());
  mallopt(M_TOP_PAD, static_cast<int>(kReserve));
  // The first block that grows the heap grows it by the pad as well.
  void* first = std::malloc(1 << 20);
  const auto begin = reinterpret_cast<std::uintptr_t>(first);
  const auto end = reinterpret_cast<std::uintptr_t>(sbrk(0));
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const std::uintptr_t from = (begin + kHuge - 1) & ~(kHuge - 1), to = end & ~(kHuge - 1);
  if (first && to > from && to - from <= 2 * kReserve)
    madvise(reinterpret_cast<void*>(from), to - from, MADV_HUGEPAGE);  // advice: may fail
  std::free(first);
#endif
}

}  // namespace

int main(int argc, char** argv) {
  tune_memory();
  sph::MpiSession mpi(argc, argv);  // a build with SPH_MPI=ON under mpirun: one rank each
  CLI::App app{"sph: smoothed particle hydrodynamics for standard gas-dynamics problems"};
  // The same entries as each snapshot's Code group and summary.json.
  app.set_version_flag("--version", [] {
    std::string text = std::string("sph ") + SPH_VERSION;
    for (const auto& [key, value] : sph::provenance().entries()) text += "\n" + key + ": " + value;
    return text;
  });
  app.require_subcommand(1);

  auto* kernels = app.add_subcommand("kernels", "list every kernel and dimension");
  std::string kernels_format = "table";
  double eta = 0.0;  // each kernel's default
  kernels->add_option("--format", kernels_format, "table or json")
      ->check(CLI::IsMember({"table", "json"}));
  kernels
      ->add_option("--eta", eta,
                   "h = eta (m/rho)^(1/D), for the neighbour number (default: each kernel's "
                   "default for the dimension)")
      ->check(CLI::PositiveNumber);

  auto* list = app.add_subcommand("list", "the named scenes in problems/");

  auto* run = app.add_subcommand("run", "run a scene (a TOML file or a name in problems/)");
  std::string scene_arg, out, restart;
  std::vector<std::string> sets;
  bool overwrite = false, dry_run = false, quiet = false;
  run->add_option("scene", scene_arg, "scene file or name")->required();
  run->add_option("--set", sets, "override a key: --set table.key=value (TOML value)");
  run->add_option("--out", out, "output folder (default output/SCENE)");
  run->add_flag("--overwrite", overwrite, "replace the results in an existing output folder");
  run->add_flag("--dry-run", dry_run, "print the resolved scene and exit");
  run->add_flag("--quiet", quiet, "no progress line");
  run->add_option("--restart", restart, "continue from this snapshot");
  int threads = 0;
  run->add_option("--threads", threads, "OpenMP threads (default: OMP_NUM_THREADS, else all cores)")
      ->check(CLI::Range(1, 4096));
  double log_interval = 60;
  run->add_option("--log-interval", log_interval,
                  "seconds between progress lines when stdout is not a terminal")
      ->check(CLI::NonNegativeNumber);

  auto* compare = app.add_subcommand("compare", "error of a snapshot against the exact solution");
  std::string snapshot, compare_format = "table", profile;
  int samples = 1000;
  compare->add_option("snapshot", snapshot, "snapshot file")->required();
  compare->add_option("--format", compare_format, "table or json")
      ->check(CLI::IsMember({"table", "json"}));
  compare->add_option("--profile", profile, "also write the exact profile as CSV to this file");
  compare->add_option("--samples", samples, "points in the exact profile")
      ->check(CLI::PositiveNumber);

  auto* map = app.add_subcommand(
      "map", "SPH interpolation of a 2D snapshot, or a slice of a 3D one, onto pixels");
  std::string map_snapshot, map_field = "density", map_out;
  int map_pixels = 256;
  double map_z = std::nan("");
  map->add_option("snapshot", map_snapshot, "snapshot file")->required();
  map->add_option("--field", map_field, "density, pressure, internal_energy or speed")
      ->check(CLI::IsMember(sph::map_fields()));
  map->add_option("--pixels", map_pixels, "pixels along the longer side")
      ->check(CLI::Range(1, 8192));
  map->add_option("--z", map_z, "3D: height of the slice (default: the middle of the box)");
  map->add_option("--out", map_out, "text file to write (rows of pixel values)")->required();

  auto* diff = app.add_subcommand(
      "diff", "whether two snapshots hold the same particles, bit for bit (exit 1 if not)");
  std::string diff_a, diff_b;
  diff->add_option("first", diff_a, "snapshot file")->required();
  diff->add_option("second", diff_b, "snapshot file")->required();

  auto* glass = app.add_subcommand(
      "glass", "relax a glass in the periodic unit box and write it as initial conditions");
  int glass_dimension = 3, glass_per_axis = 16;
  long glass_seed = 1;
  std::string glass_kernel = "cubic_spline", glass_out;
  double glass_eta = 0.0;
  glass->add_option("--dimension", glass_dimension, "2 or 3");
  glass->add_option("--per-axis", glass_per_axis, "particles per axis (N = per-axis^D)");
  glass->add_option("--seed", glass_seed, "seed of the shaken lattice it starts from");
  int glass_max_steps = sph::GlassSettings{}.max_steps;
  glass
      ->add_option("--max-steps", glass_max_steps,
                   "relaxation steps at most (it stops earlier when the density scatter "
                   "stalls; 0: the shaken lattice itself)")
      ->check(CLI::NonNegativeNumber);
  glass->add_option("--kernel", glass_kernel,
                    "kernel whose density and h the file holds (the relaxation itself uses "
                    "Wendland C4)");
  glass->add_option("--eta", glass_eta, "eta for that kernel (default: its default)")
      ->check(CLI::PositiveNumber);
  glass->add_option("--out", glass_out, "HDF5 file to write")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  // Before anything reads the thread count: provenance() records it.
  if (threads > 0) omp_set_num_threads(threads);
  try {
    if (*kernels) return command_kernels(kernels_format, eta);
    if (*list) return command_list();
    if (*run)
      return command_run(scene_arg, sets, out, overwrite, dry_run, quiet, restart, log_interval);
    if (*map) return command_map(map_snapshot, map_field, map_pixels, map_z, map_out);
    if (*diff) return command_diff(diff_a, diff_b);
    if (*glass)
      return command_glass(glass_dimension, glass_per_axis, glass_seed, glass_max_steps,
                           glass_kernel, glass_eta, glass_out);
    if (*compare) return command_compare(snapshot, compare_format, profile, samples);
  } catch (const sph::ConfigError& e) {
    if (sph::Communicator::world().root()) std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const sph::AgreedError& e) {
    // Every rank has the same error: rank 0 says it.
    if (sph::Communicator::world().root()) std::cerr << "error: " << e.what() << "\n";
    return e.config() ? 2 : 1;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
