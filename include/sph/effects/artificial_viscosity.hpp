// Artificial viscosity (effect "artificial_viscosity"): a pair term of the
// force loop in the signal-velocity form of Monaghan (1997, J. Comput. Phys.
// 136, 298),
//   Π_ij = -α_ij v_sig w_ij / ρ̄_ij  for w_ij = v_ij·r̂_ij < 0,
//   v_sig = ½ (c_i + c_j - β w_ij),  α_ij = ½ (α_i + α_j),
// with the kernel gradient averaged over h_i and h_j; heating ½ Π v_ij·∇W̄.
// Optionally the Balsara (1995, J. Comput. Phys. 121, 357) shear limiter,
// and a time-dependent α_i (its evolved state): Morris & Monaghan (1997,
// J. Comput. Phys. 136, 41) or Cullen & Dehnen (2010, MNRAS 408, 669) with
// their limiter ξ_i.
#pragma once

#include <string>
#include <variant>
#include <vector>

#include "sph/effects/contract.hpp"
#include "sph/particles.hpp"

namespace sph {

template <int D>
struct EffectSet;

enum class ViscositySwitch { none, morris_monaghan, cullen_dehnen, price_2018 };
const std::vector<std::string>& viscosity_switch_names();  // in the order of the enum
ViscositySwitch viscosity_switch_from_name(const std::string& name);

struct ViscositySettings {
  double alpha = 1.0;
  double beta = 2.0;
  bool balsara = false;
  ViscositySwitch switch_kind = ViscositySwitch::none;
  double alpha_min = 0.1;
  double alpha_max = 1.0;
  // Decay rate constant: τ = h / (decay c) for Morris & Monaghan (1997),
  // τ = h / (decay v_sig) for Cullen & Dehnen (2010), whose 2ℓ = 0.1.
  double decay = 0.1;

  bool time_dependent() const { return switch_kind != ViscositySwitch::none; }
  // Both use Cullen & Dehnen's shock indicator d(∇·v)/dt and limiter ξ.
  bool cullen_dehnen() const {
    return switch_kind == ViscositySwitch::cullen_dehnen ||
           switch_kind == ViscositySwitch::price_2018;
  }
  bool needs_velocity_gradients() const { return balsara || time_dependent(); }
};

// The viscosity's share of one pair, with the effective α_i of this pass.
struct ViscosityPairTerm {
  const double* alpha;  // effective α per particle
  double beta;
  double alpha_i = 0.0;

  void begin(Eigen::Index i) { alpha_i = alpha[i]; }
  void add(const Pair& q, double& along, double& du) const {
    const double F_mean = 0.5 * (q.Fi + q.Fj);
    const double rho_mean = 0.5 * (q.rhoi + q.rhoj);
    const double alpha_ij = 0.5 * (alpha_i + alpha[q.j]);
    const double vsig = 0.5 * (q.ci + q.cj + beta * q.approach);
    const double Pi_ij = alpha_ij * vsig * q.approach / rho_mean;  // = -α v_sig w / ρ̄
    along += q.mj * Pi_ij * F_mean;
    du += 0.5 * q.mj * Pi_ij * F_mean * q.vdotr;
  }
};

template <int D>
class ArtificialViscosity {
 public:
  using Settings = ViscositySettings;
  using PairTerms = std::variant<ViscosityPairTerm>;
  explicit ArtificialViscosity(const Settings& settings) : settings_(settings) {}
  const Settings& settings() const { return settings_; }

  void request(GradientRequest& request) const;
  // A time-dependent α starts at the scene's alpha; with no switch no α
  // field exists at all.
  void allocate(Particles<D>& particles) const;
  // Effective α_i for this pass: α_i (or the constant α) times the Balsara
  // factor |∇·v| / (|∇·v| + |∇×v| + 1e-4 c/h) when the limiter is on.
  PairTerms pair_terms(const Particles<D>& particles, const EffectSet<D>& effects);
  void apply(Particles<D>&, const ActiveSet&) const {}
  // Advances α_i over a step of length dt (the state at the end of the step
  // has just been evaluated; dt < 0 integrates backwards):
  //  - Morris & Monaghan (1997): dα/dt = -(α - α_min)/τ + max(-∇·v, 0)(α_max - α),
  //    linear in α, so advanced exactly: unconditionally stable.
  //  - Cullen & Dehnen (2010) eqs. 13-18: A_i = ξ_i max(-d(∇·v)/dt, 0) with
  //    d(∇·v)/dt from the last two evaluations, α_loc = α_max h² A / (v_sig² + h² A);
  //    α_i jumps up to α_loc at once and decays towards it with τ = h/(decay v_sig).
  void advance(Particles<D>& particles, const ActiveSet& active, const StepLengths& dt) const;
  double potential_energy(const Particles<D>&) const { return 0.0; }

 private:
  Settings settings_;
  ScalarArray alpha_effective_;
};

}  // namespace sph
