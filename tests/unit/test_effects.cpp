// The time-dependent dissipation of effects.hpp: the Cullen & Dehnen (2010)
// viscosity switch with its limiter, and the switched conductivity.
#include <gtest/gtest.h>

#include <cmath>

#include "sph/effects.hpp"
#include "sph/hydro.hpp"
#include "sph/problems.hpp"
#include "sph/right_hand_side.hpp"

namespace {

using namespace sph;

// A 2D periodic bcc lattice of unit density with a velocity field v(x).
template <class Velocity>
Particles<2> lattice_gas(int cells, Domain<2>& domain, Velocity velocity) {
  domain.lower.setZero();
  domain.upper.setOnes();
  Particles<2> p;
  const VecArray<2> x = crystal_lattice<2>(Lattice::bcc, domain.lower, domain.upper,
                                           Eigen::Vector2i::Constant(cells));
  p.resize(x.cols());
  p.position = x;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    p.velocity.col(i) = velocity(p.position.col(i));
    p.mass[i] = 1.0 / static_cast<double>(p.size());
    p.internal_energy[i] = 1.0;
    p.id[i] = i;
  }
  return p;
}

EffectSettings cullen_dehnen() {
  EffectSettings e;
  e.viscosity = ViscositySettings{};
  e.viscosity->switch_kind = ViscositySwitch::cullen_dehnen;
  e.viscosity->alpha_min = 0.0;
  e.viscosity->alpha_max = 1.0;
  return e;
}

// Particles at least `margin` from every edge of the unit box (the linear
// velocity fields below jump across the periodic boundary).
bool interior(const Vec<2>& x, double margin) {
  return (x.array() > margin).all() && (x.array() < 1.0 - margin).all();
}

TEST(CullenDehnenLimiter, IsOneInPureCompressionAndZeroInPureShear) {
  // ξ_i (CD10 eq. 18) weighs |∇·v| against the traceless shear: a uniform
  // compression has no shear (ξ = 1), a linear shear flow no divergence
  // (ξ = 0), so a shearing disc does not switch its viscosity on.
  Domain<2> domain;
  for (const bool shear : {false, true}) {
    Particles<2> p = lattice_gas(32, domain, [&](const Vec<2>& x) -> Vec<2> {
      return shear ? Vec<2>(x[1] - 0.5, 0.0) : Vec<2>(-(x - Vec<2>::Constant(0.5)));
    });
    RightHandSide<2> rhs(domain, Kernel::from_name("cubic_spline", 2), DensitySettings{},
                         EquationOfState{}, cullen_dehnen());
    rhs.evaluate(p);
    int checked = 0;
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      if (!interior(p.position.col(i), 0.2)) continue;
      ++checked;
      if (shear)
        EXPECT_LT(p.viscosity_limiter[i], 1e-12) << "particle " << i;
      else
        EXPECT_GT(p.viscosity_limiter[i], 1.0 - 1e-12) << "particle " << i;
    }
    EXPECT_GT(checked, 100);
  }
}

TEST(CullenDehnenSwitch, JumpsToTheLocalValueThenDecaysWithItsTimeScale) {
  // One particle, its gradients set by hand: with d(∇·v)/dt = -A (ξ = 1),
  // α jumps to α_loc = α_max h² A / (v_sig² + h² A) in one step; once the
  // flow stops converging it decays as exp(-dt decay v_sig / h).
  Particles<1> p(1);
  p.smoothing_length[0] = 0.1;
  p.signal_velocity[0] = 2.0;
  p.viscosity_limiter.setOnes(1);
  p.alpha.setZero(1);
  p.velocity_divergence_previous.setZero(1);
  p.velocity_divergence.setConstant(1, -30.0);
  const ArtificialViscosity<1> viscosity(*cullen_dehnen().viscosity);
  const double dt = 0.01, A = 30.0 / dt, h2A = 0.01 * A;
  viscosity.advance(p, ActiveSet::all(1), StepLengths{dt});
  const double alpha_loc = h2A / (4.0 + h2A);
  EXPECT_DOUBLE_EQ(p.alpha[0], alpha_loc);
  viscosity.advance(p, ActiveSet::all(1), StepLengths{dt});  // ∇·v unchanged: no source
  EXPECT_NEAR(p.alpha[0], alpha_loc * std::exp(-dt * 0.1 * 2.0 / 0.1), 1e-15);
  EXPECT_DOUBLE_EQ(p.velocity_divergence_previous[0], -30.0);
}

TEST(Price2018Switch, MeasuresTheShockIndicatorAgainstTheSoundSpeed) {
  // Price et al. (2018) eqs. 44-46: α_loc = min(α_max, 10 h² A / c²) and
  // decay as exp(-dt decay c / h), where Cullen & Dehnen use v_sig. A cold
  // gas (c below v_sig) ahead of a shock therefore reaches α_max sooner.
  Particles<1> p(1);
  p.smoothing_length[0] = 0.1;
  p.signal_velocity[0] = 2.0;  // ignored by this form
  p.sound_speed[0] = 1.0;
  p.viscosity_limiter.setOnes(1);
  p.alpha.setZero(1);
  p.velocity_divergence_previous.setZero(1);
  ViscositySettings settings = *cullen_dehnen().viscosity;
  settings.switch_kind = ViscositySwitch::price_2018;
  const ArtificialViscosity<1> viscosity(settings);
  const double dt = 0.01;
  // A weak compression: 10 h² A / c² = 0.3, below the ceiling.
  p.velocity_divergence.setConstant(1, -0.03);
  viscosity.advance(p, ActiveSet::all(1), StepLengths{dt});
  const double alpha_loc = 10.0 * 0.01 * (0.03 / dt) / 1.0;
  EXPECT_DOUBLE_EQ(p.alpha[0], alpha_loc);
  viscosity.advance(p, ActiveSet::all(1), StepLengths{dt});  // ∇·v unchanged: no source
  EXPECT_NEAR(p.alpha[0], alpha_loc * std::exp(-dt * 0.1 * 1.0 / 0.1), 1e-15);
  // A strong one is capped at α_max.
  p.velocity_divergence.setConstant(1, -30.0);
  viscosity.advance(p, ActiveSet::all(1), StepLengths{dt});
  EXPECT_DOUBLE_EQ(p.alpha[0], 1.0);
}

TEST(ConductivitySwitch, GrowsAtAJumpInEnergyOnlyAndIsHeldDownInShocks) {
  // u jumps across x = 0.5 (a contact at rest): α_u,i grows there from its
  // floor and stays at the floor in the uniform parts.
  Domain<1> domain;
  domain.lower.setZero();
  domain.upper.setOnes();
  Particles<1> p(200);
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    p.position(0, i) = (i + 0.5) / 200.0;
    p.mass[i] = 1.0 / 200.0;
    p.internal_energy[i] = p.position(0, i) < 0.5 ? 1.0 : 2.0;
    p.id[i] = i;
  }
  EffectSettings e;
  e.conductivity = ConductivitySettings{};
  e.conductivity->switch_kind = ConductivitySwitch::price_2008;
  e.conductivity->alpha_u_min = 0.0;
  RightHandSide<1> rhs(domain, Kernel::from_name("cubic_spline", 1), DensitySettings{},
                       EquationOfState{}, e);
  rhs.evaluate(p);
  EXPECT_EQ(p.alpha_u.maxCoeff(), 0.0);  // every particle starts at the floor
  rhs.advance_effects(p, 1e-3);
  EXPECT_GT(p.alpha_u[99], 0.01);  // next to the jump (and at the periodic one)
  EXPECT_GT(p.alpha_u[100], 0.01);
  EXPECT_EQ(p.alpha_u[50], 0.0);  // uniform u: no source
  EXPECT_EQ(p.alpha_u[150], 0.0);

  // Where the viscosity switch is fully on, conduction is held to zero.
  EffectSettings both = e;
  both.viscosity = ViscositySettings{};
  both.viscosity->switch_kind = ViscositySwitch::cullen_dehnen;
  p.alpha.setConstant(p.size(), both.viscosity->alpha_max);
  p.alpha[100] = 0.0;
  EffectSet<1> effects(both);
  const auto terms = effects.conductivity->pair_terms(p, effects);
  const double* effective = std::get<SwitchedConductivityPairTerm>(terms).alpha_u;
  EXPECT_EQ(effective[99], 0.0);
  EXPECT_EQ(effective[100], p.alpha_u[100]);
}

TEST(SwitchedDissipation, ConservesMomentumAndEnergyInThePairLoop) {
  // Per-particle α_u,i enter the pair term as ½(α_u,i + α_u,j): symmetric,
  // so conservation holds for any values (test_hydro.cpp does the same for α).
  Domain<2> domain;
  Particles<2> p = lattice_gas(16, domain, [](const Vec<2>& x) -> Vec<2> {
    return Vec<2>(std::sin(6.0 * x[1]), std::cos(4.0 * x[0]));
  });
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    p.internal_energy[i] = 1.0 + 0.5 * std::sin(9.0 * p.position(0, i));
    p.position(0, i) += 0.01 * std::sin(13.0 * p.position(1, i));
  }
  EffectSettings e = cullen_dehnen();
  e.conductivity = ConductivitySettings{};
  e.conductivity->switch_kind = ConductivitySwitch::price_2008;
  RightHandSide<2> rhs(domain, Kernel::from_name("cubic_spline", 2), DensitySettings{},
                       EquationOfState{}, e);
  rhs.evaluate(p);
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    p.alpha[i] = 0.5 + 0.5 * std::sin(3.0 * i);
    p.alpha_u[i] = 0.5 + 0.5 * std::cos(5.0 * i);
  }
  rhs.evaluate(p);
  Vec<2> momentum = Vec<2>::Zero();
  double momentum_scale = 0.0, energy = 0.0, energy_scale = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    momentum += p.mass[i] * p.acceleration.col(i);
    momentum_scale += p.mass[i] * p.acceleration.col(i).norm();
    const double kinetic = p.mass[i] * p.velocity.col(i).dot(p.acceleration.col(i));
    energy += kinetic + p.mass[i] * p.du_dt[i];
    energy_scale += std::abs(kinetic) + std::abs(p.mass[i] * p.du_dt[i]);
  }
  EXPECT_LT(momentum.norm() / momentum_scale, 1e-13);
  EXPECT_LT(std::abs(energy) / energy_scale, 1e-13);
}

}  // namespace
