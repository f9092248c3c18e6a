// The force pass: conservation by construction (antisymmetric pair terms),
// a uniform gas at rest stays at rest, and effects compute only when named.
#include <gtest/gtest.h>
#include <omp.h>

#include <Eigen/Geometry>
#include <optional>
#include <random>

#include "sph/hydro.hpp"
#include "sph/problems.hpp"
#include "sph/right_hand_side.hpp"
#include "sph/scene.hpp"
#include "sph/simulation.hpp"

namespace {

using namespace sph;

// A jittered periodic lattice with random velocities and internal energies:
// nothing about it is symmetric, so conservation cannot hold by accident.
template <int D>
Particles<D> disordered_gas(int per_axis, Domain<D>& domain, unsigned seed) {
  domain.lower.setZero();
  domain.upper.setOnes();
  Eigen::Matrix<int, D, 1> counts;
  counts.setConstant(per_axis);
  Particles<D> p;
  const VecArray<D> x = regular_lattice<D>(domain.lower, domain.upper, counts);
  p.resize(x.cols());
  p.position = x;
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    for (int k = 0; k < D; ++k) {
      p.position(k, i) += 0.2 / per_axis * unit(random);
      p.velocity(k, i) = 0.5 * unit(random);
    }
    domain.wrap(p.position.col(i));
    p.internal_energy[i] = 1.0 + 0.5 * unit(random);
    p.mass[i] = (1.0 + 0.3 * unit(random)) / static_cast<double>(p.size());
    p.id[i] = i;
  }
  return p;
}

// A disordered gas after one evaluation (h, ρ and the pair rows), for the
// tests that call the gradient pass themselves.
template <int D>
struct EvaluatedGas {
  Domain<D> domain;
  Particles<D> p;
  Kernel kernel = Kernel::from_name("cubic_spline", D);
  std::optional<RightHandSide<D>> rhs;
  EvaluatedGas(int per_axis, unsigned seed) : p(disordered_gas<D>(per_axis, domain, seed)) {
    rhs.emplace(domain, kernel, DensitySettings{}, EquationOfState{}, EffectSettings{});
    rhs->evaluate(p);
  }
  const NeighbourList& rows() const { return rhs->neighbours(); }
};

EffectSettings all_pair_effects(bool balsara, bool switch_on) {
  EffectSettings e;
  e.viscosity = ViscositySettings{};
  e.conductivity = ConductivitySettings{};
  e.viscosity->balsara = balsara;
  e.viscosity->switch_kind = switch_on ? ViscositySwitch::morris_monaghan : ViscositySwitch::none;
  return e;
}

DensitySettings with_formulation(Formulation f) {
  DensitySettings s;
  s.formulation = f;
  return s;
}

template <int D>
void check_conservation(int per_axis, const EffectSettings& effects,
                        Formulation formulation = Formulation::density_energy) {
  Domain<D> domain;
  Particles<D> p = disordered_gas<D>(per_axis, domain, 7 + D);
  RightHandSide<D> rhs(domain, Kernel::from_name("cubic_spline", D), with_formulation(formulation),
                       EquationOfState{}, effects);
  rhs.evaluate(p);
  Vec<D> momentum_rate = Vec<D>::Zero();
  double momentum_scale = 0.0, energy_rate = 0.0, energy_scale = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    momentum_rate += p.mass[i] * p.acceleration.col(i);
    momentum_scale += p.mass[i] * p.acceleration.col(i).norm();
    const double kinetic = p.mass[i] * p.velocity.col(i).dot(p.acceleration.col(i));
    const double thermal = p.mass[i] * p.du_dt[i];
    energy_rate += kinetic + thermal;
    energy_scale += std::abs(kinetic) + std::abs(thermal);
  }
  ASSERT_GT(momentum_scale, 0.0);
  EXPECT_LT(momentum_rate.norm() / momentum_scale, 1e-13) << D << "D";
  EXPECT_LT(std::abs(energy_rate) / energy_scale, 1e-13) << D << "D";
}

TEST(HydroConservation, MomentumAndEnergyWithViscosityAndConductivity) {
  check_conservation<1>(64, all_pair_effects(false, false));
  check_conservation<2>(16, all_pair_effects(false, false));
  check_conservation<3>(8, all_pair_effects(false, false));
}

TEST(HydroConservation, WithBalsaraAndSwitch) {
  check_conservation<2>(16, all_pair_effects(true, true));
  check_conservation<3>(8, all_pair_effects(true, true));
}

TEST(HydroConservation, PressureOnly) {
  check_conservation<1>(64, EffectSettings{});
  check_conservation<3>(8, EffectSettings{});
}

TEST(HydroConservation, PressureEnergyFormulation) {
  for (const EffectSettings& e : {EffectSettings{}, all_pair_effects(false, false)}) {
    check_conservation<1>(64, e, Formulation::pressure_energy);
    check_conservation<2>(16, e, Formulation::pressure_energy);
    check_conservation<3>(8, e, Formulation::pressure_energy);
  }
}

// With u the same everywhere, P̄ = (γ-1) u ρ exactly and the grad-h factor
// f_ij = 1 - G_i/q_j reduces to 1/Ω_i (G_i = q (Ω_i - 1)/Ω_i), so the
// pressure-energy force is the density-energy one: a check of P̄, of G's
// sign and size, and of how the force loop uses them. On disordered
// particles with unequal masses and a random velocity, so that nothing
// cancels by symmetry.
template <int D>
void check_pressure_energy_matches_at_uniform_u(int per_axis) {
  Domain<D> domain;
  Particles<D> p = disordered_gas<D>(per_axis, domain, 3 + D);
  p.internal_energy.setConstant(1.3);
  Particles<D> q = p;
  const EquationOfState eos;
  RightHandSide<D> de(domain, Kernel::from_name("cubic_spline", D),
                      with_formulation(Formulation::density_energy), eos, EffectSettings{});
  RightHandSide<D> pe(domain, Kernel::from_name("cubic_spline", D),
                      with_formulation(Formulation::pressure_energy), eos, EffectSettings{});
  de.evaluate(p);
  pe.evaluate(q);
  // Sums of about 60 terms of the size of the largest: a few ulps each.
  const double a_scale = p.acceleration.cwiseAbs().maxCoeff();
  const double du_scale = p.du_dt.cwiseAbs().maxCoeff();
  ASSERT_GT(a_scale, 0.0);
  ASSERT_GT(du_scale, 0.0);
  EXPECT_LT((q.pressure - p.pressure).cwiseAbs().maxCoeff(), 1e-13 * p.pressure.maxCoeff()) << D;
  EXPECT_LT((q.acceleration - p.acceleration).cwiseAbs().maxCoeff(), 1e-11 * a_scale) << D << "D";
  EXPECT_LT((q.du_dt - p.du_dt).cwiseAbs().maxCoeff(), 1e-11 * du_scale) << D << "D";
}

// The pressure-energy pass against its equations summed directly over every
// pair with the kernel's pointwise functions, where u varies (±50% between
// neighbours), so that each q_j is paired with the right particle:
// P̄_i and ∂P̄_i/∂h_i over all j (self included), G_i = h_i ∂P̄_i/∂h_i / (D ρ_i Ω_i),
// then a_i and du_i/dt as in hydro.hpp. To 1e-12 of the sum of the
// terms' magnitudes (the same terms in another order).
template <int D>
void check_pressure_energy_against_direct_sum(int per_axis) {
  Domain<D> domain;
  Particles<D> p = disordered_gas<D>(per_axis, domain, 41 + D);
  const Kernel kernel = Kernel::from_name("cubic_spline", D);
  const EquationOfState eos;
  RightHandSide<D> rhs(domain, kernel, with_formulation(Formulation::pressure_energy), eos,
                       EffectSettings{});
  rhs.evaluate(p);
  const Eigen::Index n = p.size();
  const double gm1 = eos.gamma - 1.0, H = kernel.support();
  const ScalarArray q = gm1 * p.internal_energy;
  ScalarArray P_bar = ScalarArray::Zero(n), G = ScalarArray::Zero(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    double dP_dh = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) {
      const double r = domain.separation(p.position.col(i), p.position.col(j)).norm();
      P_bar[i] += p.mass[j] * q[j] * kernel.W(r, p.smoothing_length[i]);
      dP_dh += p.mass[j] * q[j] * kernel.dW_dh(r, p.smoothing_length[i]);
    }
    G[i] = p.smoothing_length[i] * dP_dh / (D * p.density[i] * p.omega[i]);
  }
  double worst_P = 0.0, worst_a = 0.0, worst_du = 0.0, differs = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    Vec<D> a = Vec<D>::Zero(), a_scale = Vec<D>::Zero();
    double du = 0.0, du_scale = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (j == i) continue;
      const Vec<D> dx = domain.separation(p.position.col(i), p.position.col(j));
      const double r = dx.norm(), hi = p.smoothing_length[i], hj = p.smoothing_length[j];
      if (r >= H * std::max(hi, hj)) continue;
      const double Fi = kernel.dW_dr(r, hi) / r, Fj = kernel.dW_dr(r, hj) / r;
      const double ti = q[i] / P_bar[i] * (q[j] - G[i]) * Fi;
      const double tj = q[j] / P_bar[j] * (q[i] - G[j]) * Fj;
      const Vec<D> term = -p.mass[j] * (ti + tj) * dx;
      const double e = p.mass[j] * ti * (p.velocity.col(i) - p.velocity.col(j)).dot(dx);
      a += term;
      a_scale += term.cwiseAbs();
      du += e;
      du_scale += std::abs(e);
    }
    worst_P = std::max(worst_P, std::abs(p.pressure[i] - P_bar[i]) / P_bar[i]);
    differs = std::max(differs, std::abs(P_bar[i] - p.density[i] * q[i]) / P_bar[i]);
    worst_a = std::max(worst_a, (p.acceleration.col(i) - a).norm() / a_scale.norm());
    worst_du = std::max(worst_du, std::abs(p.du_dt[i] - du) / du_scale);
  }
  EXPECT_LT(worst_P, 1e-13) << D << "D";
  // u varies by ±50% between neighbours, so P̄ must differ from (γ-1) ρ u
  // by far more than round-off: this is not density-energy in disguise.
  EXPECT_GT(differs, 1e-2) << D << "D";
  EXPECT_LT(worst_a, 1e-12) << D << "D";
  EXPECT_LT(worst_du, 1e-12) << D << "D";
}

TEST(HydroPressureEnergy, PairLoopMatchesADirectSumWhereUVaries) {
  check_pressure_energy_against_direct_sum<1>(64);
  check_pressure_energy_against_direct_sum<2>(16);
  check_pressure_energy_against_direct_sum<3>(8);
}

TEST(HydroPressureEnergy, EqualsDensityEnergyWhereUIsUniform) {
  check_pressure_energy_matches_at_uniform_u<1>(64);
  check_pressure_energy_matches_at_uniform_u<2>(16);
  check_pressure_energy_matches_at_uniform_u<3>(8);
}

// A uniform periodic lattice at rest feels no force and stays at rest.
template <int D>
void check_rest(int per_axis) {
  Domain<D> domain;
  domain.lower.setZero();
  domain.upper.setOnes();
  Eigen::Matrix<int, D, 1> counts;
  counts.setConstant(per_axis);
  Particles<D> p;
  p.position = regular_lattice<D>(domain.lower, domain.upper, counts);
  const Eigen::Index n = p.position.cols();
  const VecArray<D> x0 = p.position;
  p.resize(n);
  p.position = x0;
  p.mass.setConstant(1.0 / n);
  p.internal_energy.setConstant(1.5);
  for (Eigen::Index i = 0; i < n; ++i) p.id[i] = i;
  RightHandSide<D> rhs(domain, Kernel::from_name("cubic_spline", D), DensitySettings{},
                       EquationOfState{}, all_pair_effects(false, false));
  rhs.evaluate(p);
  // Pressure gradient scale P/(rho h) = 1 / h: the acceleration is zero up
  // to round-off of sums of that size.
  const double scale = 1.0 / p.smoothing_length.maxCoeff();
  EXPECT_LT(p.acceleration.cwiseAbs().maxCoeff(), 1e-12 * scale) << D << "D";
  EXPECT_LT(p.du_dt.cwiseAbs().maxCoeff(), 1e-12) << D << "D";
}

TEST(HydroRest, UniformLatticeFeelsNoForce) {
  check_rest<1>(50);
  check_rest<2>(20);
  check_rest<3>(10);
}

TEST(HydroRest, UniformLatticeStaysAtRestOverSteps) {
  const Scene scene = load_scene_text(R"(
[problem]
generator = "uniform_box"
dimension = 2
resolution = 16
[time]
end = 0.5
[effects]
enabled = ["artificial_viscosity", "artificial_conductivity"]
)",
                                      "rest", "<test>");
  RunOptions options;
  options.out_dir = std::filesystem::temp_directory_path() / "sph_test_rest";
  options.overwrite = true;
  options.quiet = true;
  std::filesystem::remove_all(options.out_dir);
  const RunResult r = run_scene(scene, options);
  EXPECT_GT(r.steps, 10);
  EXPECT_LT(r.energy_error, 1e-13);
  std::filesystem::remove_all(options.out_dir);
}

TEST(HydroEffects, GravityIsAUniformBodyAcceleration) {
  Domain<2> domain;
  Particles<2> p = disordered_gas<2>(12, domain, 3);
  EffectSettings plain;
  EffectSettings gravity;
  gravity.gravity = GravitySettings{{0.25, -1.5, 0.0}};
  RightHandSide<2> without(domain, Kernel::from_name("cubic_spline", 2), DensitySettings{},
                           EquationOfState{}, plain);
  RightHandSide<2> with(domain, Kernel::from_name("cubic_spline", 2), DensitySettings{},
                        EquationOfState{}, gravity);
  Particles<2> q = p;
  without.evaluate(p);
  with.evaluate(q);
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    EXPECT_NEAR(q.acceleration(0, i) - p.acceleration(0, i), 0.25, 1e-12);
    EXPECT_NEAR(q.acceleration(1, i) - p.acceleration(1, i), -1.5, 1e-12);
  }
  EXPECT_EQ(q.du_dt, p.du_dt);
}

TEST(HydroEffects, FieldsExistOnlyForEffectsThatNeedThem) {
  Domain<2> domain;
  Particles<2> p = disordered_gas<2>(12, domain, 5);
  Particles<2> q = p;
  RightHandSide<2> plain(domain, Kernel::from_name("cubic_spline", 2), DensitySettings{},
                         EquationOfState{}, EffectSettings{});
  plain.evaluate(p);
  EXPECT_EQ(p.alpha.size(), 0);
  EXPECT_EQ(p.velocity_divergence.size(), 0);
  RightHandSide<2> switched(domain, Kernel::from_name("cubic_spline", 2), DensitySettings{},
                            EquationOfState{}, all_pair_effects(false, true));
  switched.evaluate(q);
  EXPECT_EQ(q.alpha.size(), q.size());
  EXPECT_EQ(q.velocity_divergence.size(), q.size());
}

// The conductivity switch alone asks for ∇²u and nothing else: the gradient
// pass then sums only that (no ∇·v, no ∇×v: those arrays stay empty), with
// the same bits as when it sums everything, and both match Brookshaw's
// ∇²u_i = 2 Σ_j m_j/ρ_j (u_i - u_j) (dW/dr)(r, h_i)/r summed over every pair.
template <int D>
void check_laplacian_alone(int per_axis) {
  EvaluatedGas<D> gas(per_axis, 17 + D);
  const Domain<D>& domain = gas.domain;
  const Kernel& kernel = gas.kernel;
  Particles<D>& p = gas.p;
  GradientRequest alone, everything;
  alone.energy_laplacian = true;
  everything = alone;
  everything.velocity_gradients = everything.cullen_dehnen_limiter = true;
  Particles<D> q = p;
  compute_velocity_gradients(p, domain, kernel, gas.rows(), alone);
  compute_velocity_gradients(q, domain, kernel, gas.rows(), everything);
  EXPECT_EQ(p.velocity_divergence.size(), 0) << D << "D";
  EXPECT_EQ(p.velocity_curl.size(), 0) << D << "D";
  EXPECT_EQ(q.velocity_divergence.size(), q.size()) << D << "D";
  ASSERT_EQ(p.energy_laplacian.size(), p.size());
  EXPECT_TRUE(p.energy_laplacian.matrix() == q.energy_laplacian.matrix()) << D << "D";
  double worst = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    double sum = 0.0, scale = 0.0;
    for (Eigen::Index j = 0; j < p.size(); ++j) {
      if (j == i) continue;
      const double r = domain.separation(p.position.col(i), p.position.col(j)).norm();
      if (r >= kernel.support() * p.smoothing_length[i]) continue;
      const double term = 2.0 * p.mass[j] / p.density[j] *
                          (p.internal_energy[i] - p.internal_energy[j]) *
                          kernel.dW_dr(r, p.smoothing_length[i]) / r;
      sum += term;
      scale += std::abs(term);
    }
    ASSERT_GT(scale, 0.0);
    worst = std::max(worst, std::abs(p.energy_laplacian[i] - sum) / scale);
  }
  EXPECT_LT(worst, 1e-12) << D << "D";  // the same terms summed in another order
}

TEST(HydroEffects, LaplacianAloneIsSummedWithoutTheVelocityGradients) {
  check_laplacian_alone<1>(64);
  check_laplacian_alone<2>(16);
  check_laplacian_alone<3>(8);
}

// With the conductivity switch and nothing that reads ∇·v (the Sod scenes),
// the force pass sums ∇²u (no ∇·v is computed): bit for bit what the
// gradient pass gives on the same list, and its forces are those of a force
// pass without the sum.
template <int D>
void check_laplacian_in_the_force_pass(int per_axis) {
  Domain<D> domain;
  Particles<D> p = disordered_gas<D>(per_axis, domain, 31 + D);
  const Kernel kernel = Kernel::from_name("cubic_spline", D);
  EffectSettings effects;
  effects.viscosity = ViscositySettings{};
  effects.conductivity = ConductivitySettings{};
  effects.conductivity->switch_kind = ConductivitySwitch::price_2008;
  RightHandSide<D> rhs(domain, kernel, DensitySettings{}, EquationOfState{}, effects);
  rhs.evaluate(p);
  EXPECT_EQ(p.velocity_divergence.size(), 0) << D << "D: no div v asked for";
  ASSERT_EQ(p.energy_laplacian.size(), p.size()) << D << "D";
  Particles<D> q = p;
  GradientRequest laplacian;
  laplacian.energy_laplacian = true;
  compute_velocity_gradients(q, domain, kernel, rhs.neighbours(), laplacian);
  EXPECT_TRUE(q.energy_laplacian.matrix() == p.energy_laplacian.matrix()) << D << "D";
  EXPECT_GT(p.energy_laplacian.cwiseAbs().maxCoeff(), 0.0) << D << "D: u varies";
  EffectSet<D> set(effects);
  Particles<D> r = p;
  compute_forces(r, domain, kernel, rhs.neighbours(), effects.viscosity->beta, set.pair_terms(r));
  EXPECT_TRUE(r.acceleration == p.acceleration) << D << "D";
  EXPECT_TRUE(r.du_dt == p.du_dt) << D << "D";
  // Without the switch's pair term there is nothing to sum it for.
  EffectSet<D> constant(EffectSettings{});
  EXPECT_THROW(compute_forces(r, domain, kernel, rhs.neighbours(), 2.0, constant.pair_terms(r),
                              nullptr, nullptr, true),
               std::logic_error);
}

TEST(HydroEffects, TheConductivitySwitchAloneHasItsLaplacianSummedInTheForcePass) {
  check_laplacian_in_the_force_pass<1>(64);
  check_laplacian_in_the_force_pass<2>(16);
  check_laplacian_in_the_force_pass<3>(8);
}

TEST(HydroEffects, ViscosityHeatsAConvergingFlowAndConductivityCoolsHotSpots) {
  // Two streams meeting: viscosity must turn kinetic energy into heat.
  Domain<1> domain;
  Particles<1> p = disordered_gas<1>(64, domain, 11);
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    p.velocity(0, i) = p.position(0, i) < 0.5 ? 1.0 : -1.0;
    p.internal_energy[i] = 1.0;
  }
  EffectSettings visc;
  visc.viscosity = ViscositySettings{};
  Particles<1> q = p;
  RightHandSide<1> pressure_only(domain, Kernel::from_name("cubic_spline", 1), DensitySettings{},
                                 EquationOfState{}, EffectSettings{});
  RightHandSide<1> viscous(domain, Kernel::from_name("cubic_spline", 1), DensitySettings{},
                           EquationOfState{}, visc);
  pressure_only.evaluate(p);
  viscous.evaluate(q);
  double extra_heating = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i)
    extra_heating += p.mass[i] * (q.du_dt[i] - p.du_dt[i]);
  EXPECT_GT(extra_heating, 0.0);

  // A hot particle in a cold uniform gas at rest loses energy to conduction.
  Particles<1> r = disordered_gas<1>(64, domain, 13);
  r.velocity.setZero();
  r.internal_energy.setConstant(1.0);
  r.internal_energy[32] = 5.0;
  EffectSettings cond;
  cond.conductivity = ConductivitySettings{};
  RightHandSide<1> conducting(domain, Kernel::from_name("cubic_spline", 1), DensitySettings{},
                              EquationOfState{}, cond);
  Particles<1> s = r;
  pressure_only.evaluate(r);
  conducting.evaluate(s);
  EXPECT_LT(s.du_dt[32] - r.du_dt[32], 0.0);
}

}  // namespace

// The pair loops (batched geometry, kernel in batches, sums in lanes) against
// the equations summed directly over every pair of particles with the
// kernel's pointwise functions: pressure, constant-α viscosity and constant
// conductivity, ∇·v and |∇×v|. eta = 2 gives about 270 neighbours in 3D, so
// every row spans several batches. The two differ only in the order of the
// sums: to 1e-12 of the sum of the terms' magnitudes.
template <int D>
void check_against_direct_sum(int per_axis, double eta) {
  Domain<D> domain;
  Particles<D> p = disordered_gas<D>(per_axis, domain, 21 + D);
  const Kernel kernel = Kernel::from_name("cubic_spline", D);
  EffectSettings effects;
  effects.viscosity = ViscositySettings{};
  effects.viscosity->balsara = true;  // asks for ∇·v and |∇×v|
  effects.viscosity->alpha = 0.8;
  effects.conductivity = ConductivitySettings{};
  DensitySettings density;
  density.eta = eta;
  RightHandSide<D> rhs(domain, kernel, density, EquationOfState{}, effects);
  rhs.evaluate(p);
  const Eigen::Index n = p.size();
  // More than one batch per row on average.
  ASSERT_GT(rhs.neighbours().total(), Kernel::kBatch * n) << "rows must span batches";
  // The Balsara-limited α per particle, as the effect hands it to the loop.
  EffectSet<D> set(effects);
  const auto terms = set.pair_terms(p);
  const auto& alpha_term = std::get<ViscosityPairTerm>(std::get<0>(terms));
  const double beta = effects.viscosity->beta, alpha_u = effects.conductivity->alpha_u;
  const double H = kernel.support();
  double worst_acc = 0.0, worst_du = 0.0, worst_div = 0.0, worst_curl = 0.0, worst_vsig = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double hi = p.smoothing_length[i];
    const double Ai = p.pressure[i] / (p.omega[i] * p.density[i] * p.density[i]);
    Vec<D> acc = Vec<D>::Zero(), acc_scale = Vec<D>::Zero();
    double du = 0, du_scale = 0, div = 0, div_scale = 0, vsig = p.sound_speed[i];
    Eigen::Vector3d curl = Eigen::Vector3d::Zero();
    double curl_scale = 0;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (j == i) continue;
      const Vec<D> dx = domain.separation(p.position.col(i), p.position.col(j));
      const double r = dx.norm(), hj = p.smoothing_length[j];
      if (r >= H * std::max(hi, hj)) continue;
      const double Fi = kernel.dW_dr(r, hi) / r, Fj = kernel.dW_dr(r, hj) / r;
      const double Aj = p.pressure[j] / (p.omega[j] * p.density[j] * p.density[j]);
      const double mj = p.mass[j];
      const Vec<D> vij = p.velocity.col(i) - p.velocity.col(j);
      const double vdotr = vij.dot(dx);
      const double approach = std::max(-vdotr / r, 0.0);
      const double F_mean = 0.5 * (Fi + Fj), rho_mean = 0.5 * (p.density[i] + p.density[j]);
      const double alpha_ij = 0.5 * (alpha_term.alpha[i] + alpha_term.alpha[j]);
      const double Pi_ij = alpha_ij * 0.5 *
                           (p.sound_speed[i] + p.sound_speed[j] + beta * approach) * approach /
                           rho_mean;
      const double vsig_u = std::sqrt(std::abs(p.pressure[i] - p.pressure[j]) / rho_mean);
      const Vec<D> a = -mj * (Ai * Fi + Aj * Fj + Pi_ij * F_mean) * dx;
      const double e = mj * Ai * Fi * vdotr + 0.5 * mj * Pi_ij * F_mean * vdotr +
                       mj * alpha_u * vsig_u * (p.internal_energy[i] - p.internal_energy[j]) /
                           rho_mean * F_mean * r;
      acc += a;
      acc_scale += a.cwiseAbs();
      du += e;
      du_scale += std::abs(e);
      vsig = std::max(vsig, 0.5 * (p.sound_speed[i] + p.sound_speed[j]) + 2.0 * approach);
      if (r < H * hi) {  // the gradient estimates gather at h_i
        div += mj * Fi * vdotr;
        div_scale += std::abs(mj * Fi * vdotr);
        Eigen::Vector3d va = Eigen::Vector3d::Zero(), xa = Eigen::Vector3d::Zero();
        va.head<D>() = vij;
        xa.head<D>() = dx;
        curl += mj * Fi * va.cross(xa);
        curl_scale += std::abs(mj * Fi) * va.norm() * xa.norm();
      }
    }
    const double norm = 1.0 / (p.omega[i] * p.density[i]);
    for (int k = 0; k < D; ++k)
      worst_acc = std::max(worst_acc, std::abs(p.acceleration(k, i) - acc[k]) / acc_scale[k]);
    worst_du = std::max(worst_du, std::abs(p.du_dt[i] - du) / du_scale);
    worst_div =
        std::max(worst_div, std::abs(p.velocity_divergence[i] + norm * div) / (norm * div_scale));
    if constexpr (D >= 2)
      worst_curl = std::max(
          worst_curl, std::abs(p.velocity_curl[i] - norm * curl.norm()) / (norm * curl_scale));
    worst_vsig = std::max(worst_vsig, std::abs(p.signal_velocity[i] - vsig) / vsig);
  }
  EXPECT_LT(worst_acc, 1e-12) << D << "D acceleration";
  EXPECT_LT(worst_du, 1e-12) << D << "D du/dt";
  EXPECT_LT(worst_div, 1e-12) << D << "D div v";
  EXPECT_LT(worst_curl, 1e-12) << D << "D curl v";
  EXPECT_LT(worst_vsig, 1e-14) << D << "D signal velocity";
}

TEST(HydroReference, PairLoopsMatchADirectSumOverAllPairs1D) {
  check_against_direct_sum<1>(400, 40.0);
}
TEST(HydroReference, PairLoopsMatchADirectSumOverAllPairs2D) {
  check_against_direct_sum<2>(40, 6.0);
}
TEST(HydroReference, PairLoopsMatchADirectSumOverAllPairs3D) {
  check_against_direct_sum<3>(12, 2.0);
}

// With the Cullen & Dehnen limiter the gradient pass sums only the velocity
// gradient matrix and takes ∇·v from its trace and |∇×v| from its
// antisymmetric part; without it, ∇·v and ∇×v are summed on their own (the
// way the direct sum above checks). The same particles must give the same
// values both ways, to round-off: the two differ only in how the same
// products are grouped, a few ulps of each of ~60 terms per particle, far
// below 1e-12 of the largest value. A curl component taken from the wrong
// entries, or from the symmetric part, changes |∇×v| at order one in this
// random velocity field (a component's sign alone would not: only the norm
// is kept).
template <int D>
void check_limiter_path_gradients(int per_axis) {
  EvaluatedGas<D> gas(per_axis, 31 + D);
  const Particles<D>& p = gas.p;
  GradientRequest plain;
  plain.velocity_gradients = true;
  GradientRequest limited = plain;
  limited.cullen_dehnen_limiter = true;
  Particles<D> a = p, b = p;
  compute_velocity_gradients(a, gas.domain, gas.kernel, gas.rows(), plain);
  compute_velocity_gradients(b, gas.domain, gas.kernel, gas.rows(), limited);
  const double div_scale = a.velocity_divergence.cwiseAbs().maxCoeff();
  const double curl_scale = a.velocity_curl.cwiseAbs().maxCoeff();
  ASSERT_GT(div_scale, 0.0);
  double worst_div = 0.0, worst_curl = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    worst_div = std::max(worst_div, std::abs(a.velocity_divergence[i] - b.velocity_divergence[i]));
    worst_curl = std::max(worst_curl, std::abs(a.velocity_curl[i] - b.velocity_curl[i]));
  }
  EXPECT_LT(worst_div, 1e-12 * div_scale) << D << "D div v";
  if constexpr (D >= 2) {
    ASSERT_GT(curl_scale, 0.0);
    EXPECT_LT(worst_curl, 1e-12 * curl_scale) << D << "D curl v";
  } else {
    EXPECT_EQ(b.velocity_curl.cwiseAbs().maxCoeff(), 0.0) << "1D has no curl";
  }
}

TEST(HydroReference, LimiterPathTakesDivergenceAndCurlFromTheGradientMatrix) {
  check_limiter_path_gradients<1>(200);
  check_limiter_path_gradients<2>(32);
  check_limiter_path_gradients<3>(12);
}

// Every pair loop, with every switch on, gives the same bits on one and on
// two threads: each particle's sums are made by one thread in a fixed order.
template <int D>
void check_thread_independence(int per_axis) {
  Domain<D> domain;
  const Particles<D> start = disordered_gas<D>(per_axis, domain, 5 + D);
  EffectSettings effects;
  effects.viscosity = ViscositySettings{};
  effects.viscosity->switch_kind = ViscositySwitch::cullen_dehnen;
  effects.conductivity = ConductivitySettings{};
  effects.conductivity->switch_kind = ConductivitySwitch::price_2008;
  auto evaluate = [&](int threads, bool active) {
    const int before = omp_get_max_threads();
    omp_set_num_threads(threads);
    Particles<D> p = start;
    RightHandSide<D> rhs(domain, Kernel::from_name("cubic_spline", D), DensitySettings{},
                         EquationOfState{}, effects);
    rhs.evaluate(p);
    if (active) {
      std::vector<std::int32_t> list;
      for (Eigen::Index i = 0; i < p.size(); i += 3) list.push_back(static_cast<std::int32_t>(i));
      rhs.evaluate_active(p, list);
    }
    omp_set_num_threads(before);
    return p;
  };
  for (bool active : {false, true}) {
    const Particles<D> one = evaluate(1, active), two = evaluate(2, active);
    EXPECT_TRUE(one.acceleration == two.acceleration) << D << "D, active " << active;
    EXPECT_TRUE(one.du_dt.matrix() == two.du_dt.matrix()) << D << "D";
    EXPECT_TRUE(one.signal_velocity.matrix() == two.signal_velocity.matrix()) << D << "D";
    EXPECT_TRUE(one.density.matrix() == two.density.matrix()) << D << "D";
    EXPECT_TRUE(one.velocity_divergence.matrix() == two.velocity_divergence.matrix()) << D << "D";
    EXPECT_TRUE(one.velocity_curl.matrix() == two.velocity_curl.matrix()) << D << "D";
    EXPECT_TRUE(one.viscosity_limiter.matrix() == two.viscosity_limiter.matrix()) << D << "D";
    EXPECT_TRUE(one.energy_laplacian.matrix() == two.energy_laplacian.matrix()) << D << "D";
  }
}

TEST(HydroThreads, EveryPairLoopGivesTheSameBitsOnOneAndTwoThreads) {
  check_thread_independence<2>(48);
  check_thread_independence<3>(16);
}
