// Named problem generators. A scene's problem.generator picks one; the
// generator declares its own problem.* keys, builds the initial particles and
// box, and, when an exact solution exists, measures a state's error against
// it. Generators contain no physics (Athena++'s pgen rule): they only read
// their parameters and fill the initial state.
//
// All generators are listed by name in the registry, src/registry.cpp.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sph/config.hpp"
#include "sph/domain.hpp"
#include "sph/kernel.hpp"
#include "sph/particles.hpp"

namespace sph {

struct Scene;

template <int D>
struct InitialState {
  Particles<D> particles;
  Domain<D> domain;
};

struct ErrorMetric {
  std::string name;  // e.g. "L1_density"
  double value;
  std::string description;
};

struct Comparison {
  std::vector<ErrorMetric> metrics;
  std::string region;  // where the comparison was made, in words
};

// An exact profile sampled for plotting: a coordinate and named columns.
struct ExactProfile {
  std::string coordinate;  // "x" or "r"
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
};

struct ProblemGenerator {
  std::string name;
  std::string description;
  Schema (*keys)();
  // How many particles generate() would make, without making them, so that
  // a scene too large for the machine is refused before anything is
  // allocated (budget.hpp). An upper bound is fine; it need not be exact.
  double (*particle_estimate)(const Scene&);
  InitialState<1> (*generate_1d)(const Scene&);
  InitialState<2> (*generate_2d)(const Scene&);
  InitialState<3> (*generate_3d)(const Scene&);
  // Null when there is no exact solution.
  Comparison (*compare_1d)(const Scene&, const Particles<1>&, const Domain<1>&, double) = nullptr;
  Comparison (*compare_2d)(const Scene&, const Particles<2>&, const Domain<2>&, double) = nullptr;
  Comparison (*compare_3d)(const Scene&, const Particles<3>&, const Domain<3>&, double) = nullptr;
  ExactProfile (*profile)(const Scene&, double time, int samples) = nullptr;
  // String keys whose default this generator chooses by dimension, as
  // (section.key, value). A scene that names none of these keys gets them,
  // written into it like kernel.eta, so the resolved scene shows what is used.
  std::vector<std::pair<std::string, std::string>> (*scene_defaults)(int dimension) = nullptr;
};

// Fills a ProblemGenerator from a struct with static members name,
// description, keys(), particle_estimate(), generate<D>(), and optionally
// compare<D>() and profile(), and scene_defaults().
template <class P>
ProblemGenerator make_generator() {
  ProblemGenerator g{P::name,
                     P::description,
                     &P::keys,
                     &P::particle_estimate,
                     &P::template generate<1>,
                     &P::template generate<2>,
                     &P::template generate<3>};
  if constexpr (requires { &P::template compare<1>; }) {
    g.compare_1d = &P::template compare<1>;
    g.compare_2d = &P::template compare<2>;
    g.compare_3d = &P::template compare<3>;
    g.profile = &P::profile;
  }
  if constexpr (requires { &P::scene_defaults; }) g.scene_defaults = &P::scene_defaults;
  return g;
}

template <int D>
InitialState<D> generate_initial_state(const Scene& scene);

// Builds the initial state for scene.dimension and discards it: runs every
// check a generator makes. Throws ConfigError like the run would.
void validate_initial_state(const Scene& scene);

// nullopt when the generator has no exact solution.
template <int D>
std::optional<Comparison> compare_with_exact(const Scene& scene, const Particles<D>& particles,
                                             const Domain<D>& domain, double time);

// The points of a lattice with `per_axis` points along each of `dimension`
// axes, as a double: it may be far beyond what an integer holds.
double lattice_points(double per_axis, int dimension);

// Lattice helpers for generators: positions of a regular lattice filling
// [lower, upper) with `counts` points per axis, offset by half a spacing.
template <int D>
VecArray<D> regular_lattice(const Vec<D>& lower, const Vec<D>& upper,
                            const Eigen::Matrix<int, D, 1>& counts);

// Crystal lattices: a box of `cells` unit cells per axis, every cell holding
// the same basis points. cubic has one point per cell; bcc two (body-centred);
// close_packed is hexagonal in 2D (cell 1 x sqrt(3), two points) and
// face-centred cubic in 3D (four points). Every kind puts its points in
// lattice_layers_per_cell evenly spaced layers along each axis; in 1D all
// kinds are the same uniform lattice. A lattice stretched along one axis (a
// 1D wave on a multi-D lattice) keeps its SPH density estimate far better as
// bcc or close_packed than as cubic: at a stretch of 2.5 the cubic spline at
// eta 1.2 over-estimates density by 11% on a cubic lattice and by 0.1% on bcc.
// glass: every cell is a copy of one periodic relaxed glass (relaxed_glass,
// below) of glass_tile(D) particles per axis: no preferred direction, at the
// price of a density scatter (0.1% for the cubic spline in 3D).
enum class Lattice { cubic, bcc, close_packed, glass };
const std::vector<std::string>& lattice_names();  // in the order of the enum
Lattice lattice_from_name(const std::string& name);
int glass_tile(int dimension);  // particles per axis of a glass cell (1 in 1D)
int lattice_layers_per_cell(Lattice lattice, int dimension);
int lattice_points_per_cell(Lattice lattice, int dimension);
// Cell edge along each axis in units of the edge along x (isotropic cells).
template <int D>
Vec<D> lattice_cell_aspect(Lattice lattice);
// `glass`: the glass in [0, 1)^D that fills each cell (Lattice::glass in 2D
// and 3D needs it; the other kinds ignore it).
template <int D>
VecArray<D> crystal_lattice(Lattice lattice, const Vec<D>& lower, const Vec<D>& upper,
                            const Eigen::Matrix<int, D, 1>& cells,
                            const VecArray<D>* glass = nullptr);

// Moves every particle by a uniform random offset of up to `fraction` of
// `spacing` per axis (fixed seed), then wraps into the domain.
template <int D>
void jitter_positions(Particles<D>& particles, const Domain<D>& domain, double fraction,
                      double spacing, long seed);

// A relaxed glass in the periodic unit box [0, 1)^D (src/problems/glass.cpp):
// per_axis^D equal-mass particles relaxed by this code's own pressure forces
// (with Wendland C4, free of pairing), from a lattice shaken by half a
// spacing with the given seed.
struct GlassSettings {
  int max_steps = 400;           // relaxation steps at most
  double tolerance = 1e-4;       // stop when the rms of rho/mean(rho) - 1 is at most this,
  int stall_steps = 20;          // or when the best rms has not fallen by
  double stall_fraction = 0.01;  // this fraction over this many steps
  double courant = 0.3;          // step: courant * min h / c
  double damping = 0.1;          // fraction of the velocity removed each step
};
template <int D>
struct Glass {
  VecArray<D> positions;       // in [0, 1)^D
  double initial_scatter = 0;  // rms of rho/mean(rho) - 1 at the shaken start
  double scatter = 0;          // the same for `positions`, the most uniform state reached
  int steps = 0;               // relaxation steps taken
};
template <int D>
Glass<D> relaxed_glass(int per_axis, std::uint64_t seed, const GlassSettings& settings = {});
// What crystal_lattice needs for `lattice`: the relaxed glass tile (glass_tile(D)
// per axis) when it is a glass in 2D or 3D, else nothing.
template <int D>
VecArray<D> glass_cell(Lattice lattice, long seed);
// The rms of rho / mean(rho) - 1 over the particles: how far from uniform.
template <int D>
double density_scatter(const Particles<D>& particles);

}  // namespace sph
