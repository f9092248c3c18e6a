// The symmetric force pass: grad-h SPH momentum and energy equations
// (Price 2012, J. Comput. Phys. 231, 759, eqs. 4.25–4.26 of section 4.2):
//   dv_i/dt = -Σ_j m_j [ P_i/(Ω_i ρ_i²) ∇_i W_ij(h_i) + P_j/(Ω_j ρ_j²) ∇_i W_ij(h_j) ]
//   du_i/dt =  P_i/(Ω_i ρ_i²) Σ_j m_j v_ij · ∇_i W_ij(h_i)
// plus the pair effects a scene enables (effects.hpp), fused into the same
// neighbour loop. Every pair term is antisymmetric bit for bit, so Σ m a = 0
// to round-off and Σ m (v·a + du/dt) = 0.
//
// The effect choice is a template flag per pair effect, resolved once per
// pass: the pair loop has no branch on options.
#pragma once

#include "sph/domain.hpp"
#include "sph/kernel.hpp"
#include "sph/neighbours.hpp"
#include "sph/particles.hpp"
#include "sph/scene.hpp"

namespace sph {

// Per-pass inputs of the pair effects, prepared outside the pair loop.
struct PairEffectInputs {
  const ScalarArray* alpha = nullptr;    // effective α_i (switch × Balsara), viscosity only
  double beta = 2.0;
  const ScalarArray* alpha_u = nullptr;  // α_u,i per particle (switched conductivity), or
  double alpha_u_constant = 1.0;         // one α_u for every pair when alpha_u is null
};

// What the gradient pass computes beyond ∇·v and |∇×v|.
struct GradientRequest {
  bool cullen_dehnen_limiter = false;  // ξ_i of Cullen & Dehnen (2010) eq. 18
  bool energy_laplacian = false;       // ∇²u for the conductivity switch
};

// Fills acceleration, du_dt and signal_velocity (overwriting them).
template <int D>
void compute_forces(Particles<D>& particles, const Domain<D>& domain, const Kernel& kernel,
                    const NeighbourList& neighbours, const EffectSettings& effects,
                    const PairEffectInputs& inputs);

// ∇·v and |∇×v| per particle (Price 2012 eq. 4.35-style estimates with the
// grad-h factor), for the Balsara limiter and the viscosity switches; and
// what `request` asks for.
template <int D>
void compute_velocity_gradients(Particles<D>& particles, const Domain<D>& domain,
                                const Kernel& kernel, const NeighbourList& neighbours,
                                const GradientRequest& request = {});

}  // namespace sph
