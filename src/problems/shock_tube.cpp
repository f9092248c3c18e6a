// Shock tube (Sod 1978 and its harder cousins): two uniform states meeting at
// x = interface, as a periodic double tube so that no wall particles are
// needed: the box [0, 2L) holds the tube on [0, L) and its mirror image on
// [L, 2L), whose interfaces are at x0 and 2L - x0. Waves of the mirror tube
// do not reach [0, L] while those of the tube stay inside it; compare()
// restricts itself to the part of [0, L] that neither tube end has touched.
//
// Equal-mass particles on lattices: the spacing ratio is rho_L/rho_R in 1D;
// in 2D/3D the transverse layers of each state are whole numbers, and the
// along-tube spacing makes up the rest of the density ratio exactly. When the
// resolution cannot give both densities exactly, the scene is rejected with
// the resolutions that would.
#include <array>
#include <cmath>
#include <optional>
#include <sstream>

#include "sph/analytic.hpp"
#include "sph/eos.hpp"
#include "sph/kernel.hpp"
#include "sph/problems.hpp"
#include "sph/scene.hpp"

namespace sph {

namespace {

struct TubeLayout {
  double length, interface;
  Lattice lattice = Lattice::cubic;
  std::array<double, 3> cell_left, cell_right;  // cell edges per axis (only the first D used)
  int cells_across_left, cells_across_right;
  long cells_along_left, cells_along_right;  // along the tube, per state
  double width;                              // transverse box size
  double mass_ratio = 1.0;                   // thin-state particle mass / dense-state one
  analytic::GasState left, right;
};

analytic::GasState state_from(const std::vector<double>& v) {
  return {v[0], v[1], v[2]};
}

// Equal-mass particles on the same kind of lattice on both sides, each as
// nearly isotropic as whole numbers of cells allow: the thin state's cells
// are the dense state's scaled by ratio^(1/D) (SWIFT's and Phantom's layout),
// rounded to whole cells across the tube; the along-tube cell makes up the
// rest of the density ratio exactly.
// problem.transverse_layers = 0: the width leaves this much room over twice
// the thin state's support, and layers are sought up to the limit.
constexpr double kAutomaticRoom = 1.1;
constexpr int kMaxAutomaticLayers = 400;

template <int D>
TubeLayout layout(const Scene& s) {
  const Config& c = s.config;
  TubeLayout t;
  t.length = c.real("problem.length");
  t.interface = c.real("problem.interface");
  t.left = state_from(c.real_list("problem.left"));
  t.right = state_from(c.real_list("problem.right"));
  t.lattice = lattice_from_name(c.string("problem.lattice"));
  for (const auto& [key, state] :
       {std::pair{"problem.left", t.left}, std::pair{"problem.right", t.right}}) {
    if (!(state.density > 0.0) || state.pressure < 0.0) {
      std::ostringstream out;
      out << s.source << ": " << key << " = [" << state.density << ", " << state.velocity << ", "
          << state.pressure << "] needs density > 0 and pressure >= 0";
      throw ConfigError(out.str());
    }
  }
  if (!(t.interface > 0.0 && t.interface < t.length))
    throw ConfigError(s.source + ": problem.interface = " + std::to_string(t.interface) +
                      " must lie inside the tube (0, problem.length = " + std::to_string(t.length) +
                      ")");
  const bool left_denser = t.left.density >= t.right.density;
  const double rho_dense = left_denser ? t.left.density : t.right.density;
  const double rho_thin = left_denser ? t.right.density : t.left.density;
  // The ratio of the states' particle number densities: the density ratio
  // with equal masses, less with lighter thin-state particles.
  t.mass_ratio = c.real("problem.mass_ratio");
  const double ratio = rho_dense / rho_thin * t.mass_ratio;
  if (!(ratio >= 1.0))
    throw ConfigError(s.source + ": problem.mass_ratio = " + std::to_string(t.mass_ratio) +
                      " would put the thin state's particles closer together than the dense "
                      "state's; give at least the density ratio " +
                      std::to_string(rho_thin / rho_dense) + " (1: equal masses)");
  const int per_cell = lattice_layers_per_cell(t.lattice, D);
  const Vec<D> aspect = lattice_cell_aspect<D>(t.lattice);
  // resolution = lattice layers per unit length along the tube (dense state).
  const double cell_x = per_cell / s.resolution;
  const int layers_named = static_cast<int>(c.integer("problem.transverse_layers"));
  if (D > 1 && layers_named % per_cell != 0)
    throw ConfigError(s.source + ": problem.transverse_layers = " + std::to_string(layers_named) +
                      " must be a multiple of " + std::to_string(per_cell) +
                      " for problem.lattice = \"" + c.string("problem.lattice") +
                      "\" (whole cells across the tube)");
  std::array<double, 3> cell_dense{}, cell_thin{};
  int cells = 1, cells_thin = 1;
  double n_dense = 0.0, n_thin = 0.0;
  // The layout for `layers` across, or why there is none: "" when it fits.
  // `room` >= 1 asks for that much more width than the minimum image needs.
  auto attempt = [&](int layers, double room) -> std::string {
    cells = D == 1 ? 1 : layers / per_cell;
    cells_thin =
        D == 1 ? 1 : std::max(1, static_cast<int>(std::lround(cells / std::pow(ratio, 1.0 / D))));
    const double transverse_ratio = D == 1 ? 1.0 : static_cast<double>(cells) / cells_thin;
    const double along_ratio = ratio / std::pow(transverse_ratio, D - 1);
    const double extent_dense = 2.0 * (left_denser ? t.interface : t.length - t.interface);
    const double extent_thin = 2.0 * (left_denser ? t.length - t.interface : t.interface);
    n_dense = extent_dense / cell_x;
    n_thin = extent_thin / (cell_x * along_ratio);
    auto whole = [](double x) { return std::abs(x - std::round(x)) < 1e-6 * std::max(1.0, x); };
    if (!whole(n_dense) || !whole(n_thin) || std::round(n_thin) < 1) {
      std::ostringstream out;
      out << s.source << ": problem.resolution = " << s.resolution << " gives " << n_dense
          << " and " << n_thin << " lattice cells along the two states; both must be whole "
          << "numbers for equal-mass particles with the exact densities " << rho_dense << " and "
          << rho_thin << ". Pick a resolution that makes " << extent_dense << " * resolution / "
          << per_cell << " and " << extent_thin << " * resolution / " << per_cell * along_ratio
          << " whole";
      if (D > 1) out << " (or change problem.transverse_layers)";
      return out.str();
    }
    t.width = cells * cell_x * (D > 1 ? aspect[D - 1] : 1.0);
    cell_dense.fill(t.width / cells);
    cell_thin.fill(t.width / cells_thin);
    cell_dense[0] = cell_x;
    cell_thin[0] = cell_x * along_ratio;
    if (D == 1) return "";
    // Minimum image: the support of the thinnest state's h must fit in half
    // the periodic width of the tube.
    const double support = s.kernel.support();
    double volume_thin = 1.0;
    for (int k = 0; k < D; ++k) volume_thin *= cell_thin[k];
    const double h_thin =
        s.eta * std::pow(volume_thin / lattice_points_per_cell(t.lattice, D), 1.0 / D);
    if (room * support * h_thin <= 0.5 * t.width) return "";
    std::ostringstream out;
    out << s.source
        << ": the tube is too narrow for the kernel: problem.transverse_layers = " << layers
        << " gives a width of " << t.width << " but the low-density state's support "
        << support * h_thin << " needs at least twice that; use problem.transverse_layers >= "
        << per_cell * static_cast<int>(std::ceil(2.0 * support * h_thin / (t.width / cells)));
    return out.str();
  };
  if (D == 1 || layers_named > 0) {
    if (const std::string why = attempt(layers_named, 1.0); !why.empty()) throw ConfigError(why);
  } else {
    // 0: the fewest layers that hold twice the thin state's support with
    // kAutomaticRoom to spare (its h grows where its density dips, and h may
    // not pass the minimum image) and give whole cells at this resolution.
    std::string why;
    int layers = per_cell;
    for (; layers <= kMaxAutomaticLayers; layers += per_cell)
      if ((why = attempt(layers, kAutomaticRoom)).empty()) break;
    if (layers > kMaxAutomaticLayers)
      throw ConfigError(s.source + ": problem.transverse_layers = 0 (automatic) finds no " +
                        "layer count up to " + std::to_string(kMaxAutomaticLayers) +
                        " that fits the kernel with whole cells; pick another " +
                        "problem.resolution or name the layers (the last tried: " + why + ")");
  }
  t.cell_left = left_denser ? cell_dense : cell_thin;
  t.cell_right = left_denser ? cell_thin : cell_dense;
  t.cells_across_left = left_denser ? cells : cells_thin;
  t.cells_across_right = left_denser ? cells_thin : cells;
  t.cells_along_left = std::lround(left_denser ? n_dense : n_thin);
  t.cells_along_right = std::lround(left_denser ? n_thin : n_dense);
  return t;
}

// The states on each side of every wave: for each interval between wave
// edges where the exact solution is constant (the two star regions and the
// undisturbed states), the signed relative error of the mean density and
// pressure of the particles in it, one kernel support (of the largest h
// there, and the central half at most) in from each edge so that the smeared
// waves themselves are left out. An L1 norm alone can hide a wrong star state (a pressure jump
// across the contact); these cannot. A plateau too narrow to measure at this resolution gives no
// metric.
template <int D>
void add_plateau_metrics(Comparison& c, const analytic::RiemannSolver& exact, const Particles<D>& p,
                         double x0, double time, double lo, double hi, double support) {
  if (exact.vacuum()) return;
  std::vector<double> edges{lo};
  for (double speed : exact.wave_speeds()) {
    const double x = x0 + speed * time;
    if (x > lo && x < hi) edges.push_back(x);
  }
  edges.push_back(hi);
  const double u_star = exact.star_velocity();
  std::optional<double> star_left, star_right;
  double star_from = lo, star_to = hi;  // where the two star plateaus' means start and end
  for (std::size_t k = 0; k + 1 < edges.size(); ++k) {
    const double a = edges[k], b = edges[k + 1];
    const analytic::GasState ea = exact.sample((a - x0) / time + 1e-12);
    const analytic::GasState eb = exact.sample((b - x0) / time - 1e-12);
    const bool constant =
        std::abs(ea.density - eb.density) <= 1e-12 * ea.density &&
        std::abs(ea.pressure - eb.pressure) <= 1e-12 * std::max(ea.pressure, 1e-300);
    if (!constant || !(ea.pressure > 0.0)) continue;
    double h_max = 0.0;
    for (Eigen::Index i = 0; i < p.size(); ++i)
      if (p.position(0, i) > a && p.position(0, i) < b)
        h_max = std::max(h_max, p.smoothing_length[i]);
    // Interior edges are smeared waves; lo and hi already carry their margins.
    // The central half of a plateau, and at least one support from a wave:
    // a smeared wave's tail decays over a few h, so as h / width falls with
    // resolution the measured mean converges to the exact state.
    const double margin = std::max(support * h_max, 0.25 * (b - a));
    const double from = k == 0 ? a : a + margin;
    const double to = k + 2 == edges.size() ? b : b - margin;
    double rho = 0.0, pressure = 0.0;
    long n = 0;
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      const double x = p.position(0, i);
      if (x < from || x > to) continue;
      rho += p.density[i];
      pressure += p.pressure[i];
      ++n;
    }
    if (n == 0) continue;
    rho /= n;
    pressure /= n;
    const double xi_mid = (0.5 * (a + b) - x0) / time;
    const bool touches_contact_right = std::abs(x0 + u_star * time - b) < 1e-12 * std::max(1.0, b);
    const bool touches_contact_left = std::abs(x0 + u_star * time - a) < 1e-12 * std::max(1.0, a);
    std::string name = xi_mid < u_star ? "left" : "right";
    if (touches_contact_right) name = "star_left";
    if (touches_contact_left) name = "star_right";
    if (name == "star_left") {
      star_left = pressure;
      star_from = from;
    }
    if (name == "star_right") {
      star_right = pressure;
      star_to = to;
    }
    std::ostringstream where;
    where << " over " << n << " particles in " << from << " <= x <= " << to;
    c.metrics.push_back({name + "_density_error", rho / ea.density - 1.0,
                         "(mean density - exact) / exact in the " + name + " state" + where.str()});
    c.metrics.push_back(
        {name + "_pressure_error", pressure / ea.pressure - 1.0,
         "(mean pressure - exact) / exact in the " + name + " state" + where.str()});
  }
  if (!(star_left && star_right)) return;
  const double p_star = exact.star_pressure();
  c.metrics.push_back({"contact_pressure_jump", (*star_right - *star_left) / p_star,
                       "(mean P right of the contact - left of it) / exact p*: 0 when the "
                       "pressure is continuous, as it must be"});
  // The largest deviation from p* from the start of the left star plateau's
  // mean to the end of the right one's (their central halves, a support
  // from the waves), the contact between them included: the pressure blip
  // a plot shows where ρ and u jump, which the plateau means average away.
  // An L∞ error at a discontinuity, so it falls with resolution only slowly.
  double peak = 0.0;
  long n = 0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const double x = p.position(0, i);
    if (x < star_from || x > star_to) continue;
    peak = std::max(peak, std::abs(p.pressure[i] - p_star) / p_star);
    ++n;
  }
  if (n == 0) return;
  std::ostringstream where;
  where << " over " << n << " particles in " << star_from << " <= x <= " << star_to;
  c.metrics.push_back({"star_pressure_peak_error", peak,
                       "largest |P - p*| / p* from the left star plateau to the right one, the "
                       "contact between them included" +
                           where.str()});
}

struct ShockTube {
  static constexpr const char* name = "shock_tube";
  static constexpr const char* description = "Riemann problem in a periodic double tube";

  static Schema keys() {
    return {
        real_list_key("problem.left", "[1.0, 0.0, 1.0]", "left state (density, velocity, pressure)",
                      3),
        real_list_key("problem.right", "[0.125, 0.0, 0.1]",
                      "right state (density, velocity, pressure)", 3),
        positive_key("problem.length", 1.0, "tube length L; the box is the double tube [0, 2L)"),
        positive_key("problem.interface", 0.5, "position of the discontinuity in (0, L)"),
        integer_key("problem.transverse_layers", 0,
                    "2D/3D: lattice layers of the denser state across the tube (periodic); 0: "
                    "the fewest that hold twice the thin state's kernel support, with 10% to "
                    "spare, and give whole cells at the resolution",
                    0, 1000),
        real_key("problem.mass_ratio", 1.0,
                 "mass of a thin-state particle over a dense-state one: 1 gives equal masses; "
                 "less puts more particles in the thin state (the density ratio: equal "
                 "spacings)",
                 0.0, 1.0, true),
        string_key("problem.lattice", "bcc",
                   "2D/3D: lattice of both states (bcc keeps its density estimate when a 1D "
                   "wave stretches it; cubic does not; glass tiles a relaxed glass of "
                   "16 x 16 (2D) or 8 x 8 x 8 (3D) particles, so layers come in 16s or 8s)",
                   lattice_names()),
    };
  }

  // The kernel whose tube comes closest to converging, measured by the
  // contact pressure jump and star states (README "Which kernel a multi-D
  // tube gets"). With the cubic spline on bcc the jump levels off near -1.3%
  // in 2D and grows in 3D (-0.25%, -0.97% at resolution 192, 384); with the
  // quintic it falls to 0.02% in 2D and stays within 0.35% in 3D up to 768.
  static std::vector<std::pair<std::string, std::string>> scene_defaults(int dimension) {
    if (dimension == 1) return {};
    return {{"kernel.name", "quintic_spline"}};
  }

  // As if the denser state filled the whole double tube: an upper bound
  // that needs none of layout()'s checks.
  static double particle_estimate(const Scene& s) {
    const std::int64_t layers = s.config.integer("problem.transverse_layers");
    if (s.dimension > 1 && layers == 0) {  // automatic: its layout decides
      const TubeLayout t = s.dimension == 2 ? layout<2>(s) : layout<3>(s);
      return 2.0 * s.config.real("problem.length") * s.resolution *
             lattice_points(t.width * s.resolution, s.dimension - 1);
    }
    return 2.0 * s.config.real("problem.length") * s.resolution *
           lattice_points(static_cast<double>(layers), s.dimension - 1);
  }

  template <int D>
  static InitialState<D> generate(const Scene& s) {
    const TubeLayout t = layout<D>(s);
    const EquationOfState eos = s.eos;
    InitialState<D> out;
    out.domain.lower.setZero();
    out.domain.upper.setConstant(t.width);
    out.domain.upper[0] = 2.0 * t.length;
    // Left state spans [-x0, x0) (wrapping), right state [x0, 2L - x0).
    const double x0 = t.interface;
    std::vector<VecArray<D>> blocks;
    std::vector<const analytic::GasState*> states;
    // Both states tile the same glass (if any), each at its own spacing.
    const VecArray<D> glass = glass_cell<D>(t.lattice, s.seed);
    for (int side = 0; side < 2; ++side) {
      Vec<D> lower = out.domain.lower, upper = out.domain.upper;
      lower[0] = side == 0 ? -x0 : x0;
      upper[0] = side == 0 ? x0 : 2.0 * t.length - x0;
      Eigen::Matrix<int, D, 1> counts;
      counts.setConstant(side == 0 ? t.cells_across_left : t.cells_across_right);
      counts[0] = static_cast<int>(side == 0 ? t.cells_along_left : t.cells_along_right);
      blocks.push_back(crystal_lattice<D>(t.lattice, lower, upper, counts, &glass));
      states.push_back(side == 0 ? &t.left : &t.right);
    }
    const Eigen::Index n = blocks[0].cols() + blocks[1].cols();
    Particles<D>& p = out.particles;
    p.resize(n);
    const double box_volume = out.domain.size().prod();
    // The tube's mass over its particles, the thin state's counting
    // mass_ratio each (with equal masses, the count n itself).
    const bool left_denser = t.left.density >= t.right.density;
    const double weight[2] = {left_denser ? 1.0 : t.mass_ratio, left_denser ? t.mass_ratio : 1.0};
    const double dense_mass = (t.left.density * 2 * x0 + t.right.density * 2 * (t.length - x0)) *
                              box_volume / (2.0 * t.length) /
                              (weight[0] * static_cast<double>(blocks[0].cols()) +
                               weight[1] * static_cast<double>(blocks[1].cols()));
    Eigen::Index i = 0;
    for (int side = 0; side < 2; ++side) {
      const analytic::GasState& st = *states[side];
      const double mass = weight[side] * dense_mass;
      for (Eigen::Index k = 0; k < blocks[side].cols(); ++k, ++i) {
        p.position.col(i) = blocks[side].col(k);
        out.domain.wrap(p.position.col(i));
        // The mirror tube moves the other way: velocity is odd about x = L.
        const bool mirror = p.position(0, i) >= t.length;
        p.velocity(0, i) = mirror ? -st.velocity : st.velocity;
        p.internal_energy[i] = eos.internal_energy(st.density, st.pressure);
        p.mass[i] = mass;
        p.id[i] = i;
        p.smoothing_length[i] = s.eta * std::pow(mass / st.density, 1.0 / D);
      }
    }
    jitter_positions(p, out.domain, s.jitter, 1.0 / s.resolution, s.seed);
    return out;
  }

  template <int D>
  static Comparison compare(const Scene& s, const Particles<D>& p, const Domain<D>&, double time) {
    const TubeLayout t = layout<D>(s);
    const analytic::RiemannSolver exact(t.left, t.right, s.eos.gamma);
    // Part of [0, L] that neither the tube's own waves leaving it nor the
    // mirror tube's waves have reached, less two kernel supports.
    const double margin =
        2.0 * s.kernel.support() * (p.size() ? p.smoothing_length.maxCoeff() : 0.0);
    const double x0 = t.interface;
    const double mirror_left = -x0 - exact.leftmost_speed() * time;
    const double mirror_right = 2.0 * t.length - x0 - exact.rightmost_speed() * time;
    // A front just outside [0, L] still smooths into it: the margin applies
    // whenever it is within reach.
    double lo = mirror_left + margin > 0.0 ? mirror_left + margin : 0.0;
    double hi = mirror_right - margin < t.length ? mirror_right - margin : t.length;
    // Moving states collide with (or leave) their mirror images at x = 0 and
    // x = L, which then act as walls: keep out of what those waves reached.
    if (t.left.velocity != 0.0) {
      const analytic::RiemannSolver end({t.left.density, -t.left.velocity, t.left.pressure}, t.left,
                                        s.eos.gamma);
      lo = std::max(lo, end.rightmost_speed() * time + margin);
    }
    if (t.right.velocity != 0.0) {
      const analytic::RiemannSolver end(
          t.right, {t.right.density, -t.right.velocity, t.right.pressure}, s.eos.gamma);
      hi = std::min(hi, t.length + end.leftmost_speed() * time - margin);
    }
    double err[3] = {0, 0, 0}, scale[3] = {0, 0, 0};
    long count = 0;
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      const double x = p.position(0, i);
      if (x < lo || x > hi) continue;
      const analytic::GasState e =
          time > 0 ? exact.sample((x - x0) / time) : (x < x0 ? t.left : t.right);
      const double sim[3] = {p.density[i], p.velocity(0, i), p.pressure[i]};
      const double ex[3] = {e.density, e.velocity, e.pressure};
      for (int q = 0; q < 3; ++q) {
        err[q] += std::abs(sim[q] - ex[q]);
        scale[q] += std::abs(ex[q]);
      }
      ++count;
    }
    Comparison c;
    std::ostringstream region;
    region << count << " particles with " << lo << " <= x <= " << hi;
    c.region = region.str();
    if (time > 0) add_plateau_metrics(c, exact, p, x0, time, lo, hi, s.kernel.support());
    const char* names[3] = {"density", "velocity", "pressure"};
    for (int q = 0; q < 3; ++q) {
      const double l1 = count ? err[q] / count : std::nan("");
      const double rel = scale[q] > 0 ? err[q] / scale[q] : std::nan("");
      c.metrics.push_back({std::string("L1_") + names[q], l1,
                           std::string("mean |") + names[q] + " - exact| over the region"});
      c.metrics.push_back({std::string("L1_") + names[q] + "_relative", rel,
                           std::string("L1_") + names[q] + " / mean |exact " + names[q] + "|"});
    }
    return c;
  }

  static ExactProfile profile(const Scene& s, double time, int samples) {
    const TubeLayout t = layout<1>(s);
    const analytic::RiemannSolver exact(t.left, t.right, s.eos.gamma);
    ExactProfile out{"x", {"density", "velocity", "pressure", "internal_energy"}, {}};
    for (int k = 0; k < samples; ++k) {
      const double x = t.length * (k + 0.5) / samples;
      const analytic::GasState e =
          time > 0 ? exact.sample((x - t.interface) / time) : (x < t.interface ? t.left : t.right);
      const double u = e.density > 0 ? e.pressure / ((s.eos.gamma - 1.0) * e.density) : 0.0;
      out.rows.push_back({x, e.density, e.velocity, e.pressure, u});
    }
    return out;
  }
};

}  // namespace

ProblemGenerator shock_tube_generator() {
  return make_generator<ShockTube>();
}

}  // namespace sph
