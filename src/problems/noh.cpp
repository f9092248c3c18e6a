// Noh (1987) implosion: cold uniform gas streaming radially inward at unit
// speed, v = -r_hat (1D: v = -sign(x - centre)), onto the centre; an
// accretion shock moves out at (gamma - 1)/2 (t/3 for gamma = 5/3), behind
// which the gas is at rest at density rho0 ((gamma+1)/(gamma-1))^D (4, 16, 64).
//
// Outer boundary. The gas fills the ball r < L (1D: the segment |x| < L)
// about the centre of the open box [0, 2L]^D (lower corner 0, as yt
// assumes). No particle ever moves outward: ahead of the shock the gas is in
// free fall, behind it at rest, so the open box always contains every
// particle and no boundary particles are needed. Since the inflow is cold,
// the outer edge of the ball (missing neighbours, density underestimated)
// exerts no pressure and the inflow stays ballistic: the edge moves in to
// L - t and the gas inside it follows the exact (infinite-medium) solution.
// A run must therefore end before L - t approaches the shock, e.g. L = 1 and
// t <= 0.6 (edge at 0.4, shock at 0.2).
//
// Wall heating. SPH (like every shock-capturing scheme) overheats the first
// gas to reach the centre: the artificial viscosity turns more than the
// inflow's kinetic energy into heat there, so the central density falls
// below the plateau (Noh 1987's "wall heating"). compare() therefore
// measures the plateau only outside a few post-shock smoothing lengths
// (problem.wall_exclusion) and reports the central density separately.
//
// compare(): the plateau density (mean over particles with
// r_wall < r < 0.8 R_shock) relative to the exact one; the shock radius,
// measured where the density binned in shells of one post-shock spacing falls
// (scanning in from outside) through half-way between the pre-shock density
// rho0 ((gamma+1)/(gamma-1))^(D-1) and the post-shock one, against
// (gamma-1) t / 2; the central density (r < r_wall) relative to the plateau;
// and the particle-weighted L1 of the binned density for r_wall < r < 1.5 R.
#include <cmath>
#include <sstream>
#include <vector>

#include "radial_bins.hpp"
#include "sph/analytic.hpp"
#include "sph/kernel.hpp"
#include "sph/problems.hpp"
#include "sph/scene.hpp"

namespace sph {

namespace {

struct NohImplosion {
  static constexpr const char* name = "noh";
  static constexpr const char* description =
      "Noh implosion: cold gas streaming onto the centre of an open box (exact)";

  static Schema keys() {
    return {
        positive_key("problem.density", 1.0, "density rho0 of the inflow"),
        positive_key("problem.internal_energy", 1e-6,
                     "specific internal energy of the inflow (the exact solution takes 0)"),
        positive_key("problem.radius", 1.0,
                     "the gas fills r < radius L; the open box is [0, 2L]^D"),
        positive_key("problem.wall_exclusion", 10.0,
                     "compare(): the plateau excludes r < this many post-shock smoothing lengths"),
    };
  }

  // Its problem.* keys, read once.
  struct Parameters {
    double density, internal_energy, radius, wall_exclusion;
    explicit Parameters(const Scene& s)
        : density(s.config.real("problem.density")),
          internal_energy(s.config.real("problem.internal_energy")),
          radius(s.config.real("problem.radius")),
          wall_exclusion(s.config.real("problem.wall_exclusion")) {}
  };

  // The whole lattice across the box; only the ball r < L is kept.
  static double particle_estimate(const Scene& s) {
    return lattice_points(2.0 * Parameters(s).radius * s.resolution, s.dimension);
  }

  template <int D>
  static InitialState<D> generate(const Scene& s) {
    if (s.eos.kind != EquationOfState::Kind::ideal_gas)
      throw ConfigError(s.source + ": the Noh implosion needs eos.name = \"ideal_gas\"");
    const Parameters q(s);
    const double L = q.radius;
    const double rho0 = q.density;
    const double cells = 2.0 * L * s.resolution;
    const long per_axis = std::lround(cells);
    if (std::abs(per_axis - cells) > 1e-6 * std::max(1.0, cells) || per_axis < 8)
      throw ConfigError(s.source +
                        ": 2 * problem.radius * problem.resolution = " + std::to_string(cells) +
                        " must be a whole number >= 8 (lattice points across the box)");
    InitialState<D> out;
    out.domain.lower.setZero();
    out.domain.upper.setConstant(2.0 * L);
    out.domain.boundary.fill(Boundary::open);
    const Vec<D> centre = Vec<D>::Constant(L);
    Eigen::Matrix<int, D, 1> counts;
    counts.setConstant(static_cast<int>(per_axis));
    const VecArray<D> lattice = regular_lattice<D>(out.domain.lower, out.domain.upper, counts);
    std::vector<Eigen::Index> inside;
    for (Eigen::Index k = 0; k < lattice.cols(); ++k)
      if ((lattice.col(k) - centre).norm() < L) inside.push_back(k);
    const double spacing = 2.0 * L / static_cast<double>(per_axis);
    Particles<D>& p = out.particles;
    p.resize(static_cast<Eigen::Index>(inside.size()));
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      p.position.col(i) = lattice.col(inside[i]);
      p.id[i] = i;
    }
    p.mass.setConstant(rho0 * std::pow(spacing, D));
    p.internal_energy.setConstant(q.internal_energy);
    p.smoothing_length.setConstant(s.eta * spacing);
    jitter_positions(p, out.domain, s.jitter, spacing, s.seed);
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      const Vec<D> d = p.position.col(i) - centre;
      const double r = d.norm();
      p.velocity.col(i) = r > 0.0 ? Vec<D>(-d / r) : Vec<D>::Zero();
    }
    return out;
  }

  template <int D>
  static Comparison compare(const Scene& s, const Particles<D>& p, const Domain<D>& domain,
                            double time) {
    const Parameters q(s);
    const analytic::Noh noh(D, s.eos.gamma, q.density);
    const double rho0 = q.density;
    const double L = q.radius;
    const double compression = (s.eos.gamma + 1.0) / (s.eos.gamma - 1.0);
    const double rho_post = rho0 * std::pow(compression, D);
    const double rho_pre = rho0 * std::pow(compression, D - 1);
    const double R = noh.shock_radius(time);
    const double mass = p.size() ? p.mass[0] : 0.0;
    const double spacing_post = std::pow(mass / rho_post, 1.0 / D);
    const double r_wall = q.wall_exclusion * s.eta * spacing_post;
    const Vec<D> centre = 0.5 * (domain.lower + domain.upper);
    // The inflow is exact inside its ballistic edge at L - t, less one
    // kernel support of the lattice h, over which the edge's missing
    // neighbours lower the SPH density (the edge is compressed, so its own h
    // is smaller).
    const double support = s.kernel.support();
    const double r_valid = L - time - support * s.eta / s.resolution;
    const double r_hi = std::min(1.5 * R, r_valid);
    const double nan = std::nan("");

    double plateau_sum = 0, centre_sum = 0;
    long plateau_n = 0, centre_n = 0;
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      const double r = radial::radius(domain, p, i, centre);
      if (r < r_wall) {
        centre_sum += p.density[i];
        ++centre_n;
      } else if (r < 0.8 * R) {
        plateau_sum += p.density[i];
        ++plateau_n;
      }
    }
    const double plateau = plateau_n ? plateau_sum / plateau_n : nan;
    double R_sph = nan, l1 = nan, scale = nan;
    long l1_n = 0;
    if (R > 0.0 && r_hi > r_wall) {
      const radial::Bins bins = radial::bin_density(domain, p, centre, spacing_post, r_hi);
      R_sph = radial::outermost_crossing(bins, 0.5 * (rho_pre + rho_post));
      double err = 0, sum = 0;
      for (std::size_t b = 0; b < bins.count.size(); ++b) {
        if (!bins.count[b] || bins.centre(b) < r_wall) continue;
        const double ex = noh.sample(bins.centre(b), time).density;
        err += bins.count[b] * std::abs(bins.mean(b) - ex);
        sum += bins.count[b] * ex;
        l1_n += bins.count[b];
      }
      if (l1_n) {
        l1 = err / l1_n;
        scale = sum / l1_n;
      }
    }
    Comparison c;
    std::ostringstream region;
    region << plateau_n << " particles on the plateau " << r_wall << " < r < 0.8 R = " << 0.8 * R
           << "; " << l1_n << " in shells " << r_wall << " < r < " << r_hi
           << " for L1; wall-heating core r < " << r_wall << " (" << centre_n << " particles)";
    c.region = region.str();
    c.metrics.push_back({"plateau_density", plateau, "mean density on the plateau"});
    c.metrics.push_back({"plateau_density_error", plateau / rho_post - 1.0,
                         "plateau_density / (rho0 ((gamma+1)/(gamma-1))^D) - 1"});
    c.metrics.push_back({"shock_radius", R_sph,
                         "outermost radius where the binned density reaches (pre + post) / 2"});
    c.metrics.push_back({"shock_radius_exact", R, "(gamma - 1) t / 2"});
    c.metrics.push_back({"shock_radius_error", (R_sph - R) / R, "(shock_radius - exact) / exact"});
    c.metrics.push_back({"centre_density_relative",
                         centre_n ? centre_sum / centre_n / rho_post : nan,
                         "mean density in the wall-heated core / exact plateau"});
    c.metrics.push_back({"L1_density", l1, "particle-weighted mean |binned density - exact|"});
    c.metrics.push_back(
        {"L1_density_relative", l1 / scale, "L1_density / particle-weighted mean exact density"});
    return c;
  }

  static ExactProfile profile(const Scene& s, double time, int samples) {
    const Parameters q(s);
    const analytic::Noh noh(s.dimension, s.eos.gamma, q.density);
    const double u0 = q.internal_energy;
    const double edge = q.radius - time;  // the ballistic outer edge
    ExactProfile out{"r", {"density", "velocity", "pressure", "internal_energy"}, {}};
    for (int k = 0; k < samples && edge > 0.0; ++k) {
      const double r = edge * (k + 0.5) / samples;
      analytic::GasState e = noh.sample(r, time);
      double u = e.density > 0 ? e.pressure / ((s.eos.gamma - 1.0) * e.density) : 0.0;
      if (r > noh.shock_radius(time)) {  // the cold inflow carries its small u0
        u = u0;
        e.pressure = (s.eos.gamma - 1.0) * e.density * u0;
      }
      out.rows.push_back({r, e.density, e.velocity, e.pressure, u});
    }
    return out;
  }
};

}  // namespace

ProblemGenerator noh_generator() {
  return make_generator<NohImplosion>();
}

}  // namespace sph
