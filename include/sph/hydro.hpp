// The symmetric force pass: grad-h SPH momentum and energy equations
// (Price 2012, J. Comput. Phys. 231, 759, eqs. 4.25–4.26 of section 4.2):
//   dv_i/dt = -Σ_j m_j [ P_i/(Ω_i ρ_i²) ∇_i W_ij(h_i) + P_j/(Ω_j ρ_j²) ∇_i W_ij(h_j) ]
//   du_i/dt =  P_i/(Ω_i ρ_i²) Σ_j m_j v_ij · ∇_i W_ij(h_i)
// plus the pair terms of the effects a scene enables (effects.hpp), fused
// into the same neighbour loop. Every pair term is antisymmetric bit for bit,
// so Σ m a = 0 to round-off and Σ m (v·a + du/dt) = 0.
//
// The loop is a template over the enabled effects' pair-term types (see
// effects/contract.hpp), chosen once per pass: the pair loop has no branch on
// options, and an effect that is off adds nothing to it.
#pragma once

#include <functional>

#include "sph/active_set.hpp"
#include "sph/domain.hpp"
#include "sph/effects.hpp"
#include "sph/kernel.hpp"
#include "sph/neighbours.hpp"
#include "sph/particles.hpp"

namespace sph {

// Fills acceleration, du_dt and signal_velocity (overwriting them). The
// time-step signal speed counts an approach speed w with the factor
// max(2, signal_beta / 2): at least the viscosity's own (β/2 per unit of
// approach speed), and never less than Phantom's c + 2|w|. With `active`,
// only those particles (row k of `neighbours` is particle active.index(k));
// the others keep what they have.
//
// With `pressure_energy` (compute_pressure_sums) the pressure term is that
// of pressure-energy SPH (Hopkins 2013, MNRAS 428, 2840, eqs. 17-19), with
// q = (γ-1) u and the grad-h factor f_ij = 1 - G_i / q_j:
//   dv_i/dt = -Σ_j m_j [ B_i (q_j - G_i) ∇_i W_ij(h_i) + B_j (q_i - G_j) ∇_i W_ij(h_j) ]
//   du_i/dt =  Σ_j m_j B_i (q_j - G_i) v_ij · ∇_i W_ij(h_i),   B_i = q_i / P̄_i,
// as antisymmetric as the density-energy one.
struct PressureEnergyFactors {
  const double* weight = nullptr;  // B_i = (γ-1) u_i / P̄_i
  const double* h_term = nullptr;  // G_i = h_i ∂P̄_i/∂h_i / (D ρ_i Ω_i)
  double gamma_minus_1 = 2.0 / 3.0;
};

//
// With `energy_laplacian` the pass also fills energy_laplacian with ∇²u, bit
// for bit what compute_velocity_gradients would give (for the conductivity
// switch, whose pair term must then be in `pair_terms`): that switch reads
// ∇²u only after the step, so when nothing else asks for velocity
// gradients their pass is not needed at all.
template <int D>
void compute_forces(Particles<D>& particles, const Domain<D>& domain, const Kernel& kernel,
                    const NeighbourList& neighbours, double signal_beta,
                    const PairTermSet<D>& pair_terms, const ActiveSet* active = nullptr,
                    const PressureEnergyFactors* pressure_energy = nullptr,
                    bool energy_laplacian = false);

// Pressure-energy SPH's pressure (all particles, global steps): at each
// particle's h from the density pass,
//   P̄_i = Σ_j (γ-1) m_j u_j W_ij(h_i)   (self included),
// written to `pressure`, and the factors B_i and G_i of compute_forces.
// A particle with P̄_i = 0 (no internal energy around it) gets B_i = 0.
template <int D>
void compute_pressure_sums(Particles<D>& particles, const Domain<D>& domain, const Kernel& kernel,
                           const NeighbourList& neighbours, double gamma, ScalarArray& weight,
                           ScalarArray& h_term);

// ∇·v and |∇×v| per particle (Price 2012 eq. 4.35-style estimates with the
// grad-h factor), for the Balsara limiter and the viscosity switches; and
// what `request` asks for.
template <int D>
void compute_velocity_gradients(Particles<D>& particles, const Domain<D>& domain,
                                const Kernel& kernel, const NeighbourList& neighbours,
                                const GradientRequest& request = {},
                                const ActiveSet* active = nullptr,
                                const std::function<void()>& after_sums = {});

}  // namespace sph
