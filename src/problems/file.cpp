// Initial conditions from the user's own HDF5 file (SWIFT/GADGET layout: a
// SWIFT example's makeIC output, a relaxed glass, or a snapshot of this code):
// problem.generator = "file", problem.file = the path. The file gives the
// particles and the box (snapshot.hpp, read_initial_conditions); the scene
// gives the boundaries and everything else. No exact solution.
#include <cmath>
#include <filesystem>

#include "sph/kernel.hpp"
#include "sph/problems.hpp"
#include "sph/scene.hpp"
#include "sph/snapshot.hpp"

namespace sph {

namespace {

namespace fs = std::filesystem;

struct FileInitialConditions {
  static constexpr const char* name = "file";
  static constexpr const char* description =
      "particles from an HDF5 initial-conditions file (problem.file)";

  static Schema keys() {
    return {
        string_key("problem.file", "",
                   "HDF5 file in SWIFT/GADGET layout: PartType0 Coordinates, Velocities, Masses, "
                   "InternalEnergy (SmoothingLength, ParticleIDs optional), Header BoxSize, "
                   "Dimension; relative to the working folder, else to the scene's folder"),
        bool_key("problem.periodic", true, "periodic boundaries on every axis (false: open)"),
    };
  }

  static fs::path resolve_path(const Scene& s) {
    const std::string given = s.config.string("problem.file");
    if (given.empty())
      throw ConfigError(s.source +
                        ": problem.file is required with problem.generator = \"file\"; give the "
                        "path of an HDF5 initial-conditions file");
    const fs::path path(given);
    if (path.is_absolute() || fs::exists(path)) return path;
    const fs::path beside_scene = fs::path(s.source).parent_path() / path;
    if (fs::exists(beside_scene)) return beside_scene;
    return path;  // the reader reports that it does not exist
  }

  static double particle_estimate(const Scene& s) {
    return static_cast<double>(initial_conditions_particle_count(resolve_path(s)));
  }

  template <int D>
  static InitialState<D> generate(const Scene& s) {
    const Kernel kernel = s.kernel;
    InitialConditions<D> ic =
        read_initial_conditions<D>(resolve_path(s), 2.0 * kernel.standard_deviation());
    InitialState<D> out;
    out.domain.lower = ic.lower;
    out.domain.upper = ic.upper;
    const bool periodic = s.config.boolean("problem.periodic");
    for (int k = 0; k < D; ++k)
      out.domain.boundary[k] = periodic ? Boundary::periodic : Boundary::open;
    out.particles = std::move(ic.particles);
    Particles<D>& p = out.particles;
    if (!ic.has_smoothing_length) {
      // The density iteration's first guess: h = eta (m / mean density)^(1/D).
      const double volume = (out.domain.upper - out.domain.lower).prod();
      const double mean_density = p.mass.sum() / volume;
      for (Eigen::Index i = 0; i < p.size(); ++i)
        p.smoothing_length[i] = s.eta * std::pow(p.mass[i] / mean_density, 1.0 / D);
    }
    return out;
  }
};

}  // namespace

ProblemGenerator file_generator() {
  return make_generator<FileInitialConditions>();
}

}  // namespace sph
