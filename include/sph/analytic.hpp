// Exact solutions of the Euler equations for an ideal gas, used as references
// by the regression tests and by `sph compare`.
//
// The module owns three classical problems and nothing else: the Riemann
// problem (Toro, "Riemann Solvers and Numerical Methods for Fluid Dynamics",
// 3rd ed., ch. 4), the Sedov–Taylor point blast (Kamm & Timmes 2007,
// LA-UR-07-2849, standard case with uniform ambient density) and the Noh
// implosion (Noh 1987, J. Comput. Phys. 72, 78). Each is a small value type
// that is built once from the problem's constants, precomputes whatever is
// expensive (p*, the Sedov energy integral), and is then sampled pointwise.
// Nothing here knows about particles; the comparison code maps particle
// positions to the similarity variable and calls `sample`.
//
// All velocities are along the problem's one coordinate: x for Riemann,
// the radius for Sedov and Noh (positive outward).
#pragma once

#include <vector>

namespace sph::analytic {

struct GasState {
  double density;
  double velocity;
  double pressure;
};

// Exact solution of the Riemann problem for the ideal-gas Euler equations
// (Toro ch. 4): Newton iteration on the pressure function f(p) = 0 (eq. 4.5),
// every wave pattern, vacuum initial states (density 0 on one or both sides,
// which must then have pressure 0) and generated vacuum (Toro 4.6).
class RiemannSolver {
 public:
  // Throws std::invalid_argument if gamma <= 1, a density or pressure is
  // negative or not finite, or a vacuum side (density 0) has nonzero pressure.
  RiemannSolver(GasState left, GasState right, double gamma);

  // Star-region values. When a vacuum is present they are 0 (p*, rho*L, rho*R)
  // and u* is the mid-point of the vacuum's two edge speeds.
  double star_pressure() const { return p_star_; }
  double star_velocity() const { return u_star_; }
  double star_density_left() const { return rho_star_left_; }
  double star_density_right() const { return rho_star_right_; }
  bool vacuum() const { return vacuum_; }

  // The state at xi = (x - x0) / t.
  GasState sample(double xi) const;

  // Fastest left- and right-moving signal speeds: outside
  // [leftmost_speed(), rightmost_speed()] the solution is the initial state.
  double leftmost_speed() const;
  double rightmost_speed() const;

  // Speeds of every wave edge (shocks, rarefaction heads and tails, contact,
  // vacuum fronts), ascending; the solution is smooth between consecutive ones.
  std::vector<double> wave_speeds() const;

  double gamma() const { return gamma_; }

 private:
  void solve_star_region();
  // Toro eq. 4.6–4.7 and its derivative, for one side.
  void pressure_function(double p, const GasState& side, double sound_speed, double& f,
                         double& df) const;
  double pressure_function_sum(double p, double& df) const;
  double initial_guess() const;
  double shock_mass_flux(const GasState& side) const;
  GasState sample_left(double xi) const;
  GasState sample_right(double xi) const;

  GasState left_;
  GasState right_;
  double gamma_;
  double sound_left_;
  double sound_right_;
  bool vacuum_left_;   // initial left state is vacuum
  bool vacuum_right_;  // initial right state is vacuum
  bool vacuum_ = false;
  double p_star_ = 0.0;
  double u_star_ = 0.0;
  double rho_star_left_ = 0.0;
  double rho_star_right_ = 0.0;
};

// Sedov–Taylor point blast: energy E released at the origin at t = 0 into a
// uniform cold gas of density rho0 (Kamm & Timmes 2007, standard case with
// omega = 0). dimension 1/2/3 is planar/cylindrical/spherical.
//
// Energy convention: E is the total energy of the flow, i.e. the integral of
// rho u^2/2 + p/(gamma-1) over all of space with dV = 2 dx (planar: both sides
// of the plane x = 0), 2 pi r dr (per unit length), 4 pi r^2 dr. Kamm & Timmes'
// planar alpha counts one side only and is half of ours.
//
// The standard case requires gamma < 7 in 3D; gamma = 2 is the omega_3
// special case of Kamm & Timmes (exponents singular) and is rejected.
class SedovTaylor {
 public:
  // Throws std::invalid_argument outside dimension 1..3, 1 < gamma (< 7 in 3D,
  // |gamma - 2| > 1e-6), energy > 0, rho0 > 0.
  SedovTaylor(int dimension, double gamma, double energy, double rho0);

  // R(t) = xi0 (E t^2 / rho0)^(1/(D+2)).
  double shock_radius(double t) const;
  double xi0() const { return xi0_; }
  // E = alpha rho0 R^(D+2) / t^2, so xi0 = alpha^(-1/(D+2)).
  double alpha() const { return alpha_; }

  // State at radius r >= 0 (|x| in 1D) and time t > 0; velocity radial.
  // Ahead of the shock (r > R) it is the ambient (rho0, 0, 0).
  GasState sample(double r, double t) const;

 private:
  // Similarity functions of Kamm & Timmes eqs. 38–41 at y = log(c V - 1).
  struct Profile {
    double lambda;       // r / R
    double v;            // similarity velocity V: u = V r / t
    double g;            // rho / rho_2
    double h;            // p / p_2
    double dlog_lambda;  // d log(lambda) / dy
  };
  Profile profile(double y) const;
  double solve_for_y(double lambda) const;
  double energy_integral() const;

  int dimension_;
  double gamma_;
  double energy_;
  double rho0_;
  // Kamm & Timmes eqs. 33–37 (a..e) and 42–47 (alpha_0..alpha_5).
  double a_, b_, c_, d_, e_;
  double a0_, a1_, a2_, a3_, a4_, a5_;
  double y_shock_;  // y at the shock, where V = V_2 = 4 / ((D+2)(gamma+1))
  double alpha_;
  double xi0_;
};

// Noh implosion: cold gas of density rho0 streaming radially inward at unit
// speed (velocity -r_hat) onto the origin, dimension 1/2/3. An accretion shock
// moves out at (gamma-1)/2; behind it the gas is at rest with density
// rho0 ((gamma+1)/(gamma-1))^D and specific energy 1/2.
class Noh {
 public:
  // Throws std::invalid_argument outside dimension 1..3, gamma <= 1, rho0 <= 0.
  Noh(int dimension, double gamma, double rho0 = 1.0);

  double shock_radius(double t) const;
  // State at radius r >= 0 (|x| in 1D) and time t >= 0; velocity radial
  // (negative = inward).
  GasState sample(double r, double t) const;

 private:
  int dimension_;
  double gamma_;
  double rho0_;
};

}  // namespace sph::analytic
