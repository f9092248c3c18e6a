// Artificial conductivity (effect "artificial_conductivity"): a pair term of
// the force loop, Price (2008, J. Comput. Phys. 227, 10040) eq. 28,
//   du_i += Σ_j m_j α_u,ij v_sig^u (u_i - u_j) / ρ̄_ij  r̂_ij·∇W̄_ij,  α_u,ij = ½(α_u,i + α_u,j),
//   v_sig^u = sqrt(|P_i - P_j| / ρ̄_ij).
// Optionally switched (its evolved state): α_u,i grows with |∇²u| (Price 2008
// eq. 34) and is held down where the viscosity switch is on (Borrow et al.
// 2022, MNRAS 511, 2367, SPHENIX eq. 28).
#pragma once

#include <cmath>
#include <string>
#include <variant>
#include <vector>

#include "sph/effects/contract.hpp"
#include "sph/particles.hpp"

namespace sph {

template <int D>
struct EffectSet;

enum class ConductivitySwitch { none, price_2008 };
const std::vector<std::string>& conductivity_switch_names();  // in the order of the enum
ConductivitySwitch conductivity_switch_from_name(const std::string& name);

struct ConductivitySettings {
  double alpha_u = 1.0;  // constant α_u, or the ceiling of the switched α_u,i
  ConductivitySwitch switch_kind = ConductivitySwitch::none;
  double alpha_u_min = 0.0;
  double decay = 0.1;  // τ = h / (decay v_sig)
  bool switched() const { return switch_kind != ConductivitySwitch::none; }
};

// One α_u for every pair: a per-particle array would cost a scattered load
// per pair that a constant α_u need not pay.
struct ConstantConductivityPairTerm {
  double alpha_u;
  void begin(Eigen::Index) {}
  void add(const Pair& q, double&, double& du) const {
    const double F_mean = 0.5 * (q.Fi + q.Fj);
    const double rho_mean = 0.5 * (q.rhoi + q.rhoj);
    const double vsig_u = std::sqrt(std::abs(q.Pi - q.Pj) / rho_mean);
    du += q.mj * alpha_u * vsig_u * (q.ui - q.uj) / rho_mean * F_mean * q.r;
  }
};

// α_u,i per particle (the switch).
struct SwitchedConductivityPairTerm {
  const double* alpha_u;  // effective α_u per particle
  double alpha_u_i = 0.0;
  void begin(Eigen::Index i) { alpha_u_i = alpha_u[i]; }
  void add(const Pair& q, double&, double& du) const {
    const double F_mean = 0.5 * (q.Fi + q.Fj);
    const double rho_mean = 0.5 * (q.rhoi + q.rhoj);
    const double vsig_u = std::sqrt(std::abs(q.Pi - q.Pj) / rho_mean);
    const double alpha_uij = 0.5 * (alpha_u_i + alpha_u[q.j]);
    du += q.mj * alpha_uij * vsig_u * (q.ui - q.uj) / rho_mean * F_mean * q.r;
  }
};

template <int D>
class ArtificialConductivity {
 public:
  using Settings = ConductivitySettings;
  using PairTerms = std::variant<ConstantConductivityPairTerm, SwitchedConductivityPairTerm>;
  explicit ArtificialConductivity(const Settings& settings) : settings_(settings) {}
  const Settings& settings() const { return settings_; }

  void request(GradientRequest& request) const;
  // A switched α_u,i starts at its floor: conduction only where |∇²u| asks
  // for it (a cold ambient gas would otherwise keep α_u = α_u,max until the
  // shock arrives, τ = h / (l v_sig) being long where v_sig is small).
  void allocate(Particles<D>& particles) const;
  // The constant α_u, or the switched α_u,i held below α_u (1 - α_i / α_max)
  // when a viscosity switch runs (SPHENIX eq. 28): conduction at contacts,
  // not on top of the viscosity in shocks.
  PairTerms pair_terms(const Particles<D>& particles, const EffectSet<D>& effects);
  void apply(Particles<D>&, const ActiveSet&) const {}
  // Price (2008) switch: dα_u/dt = -(α_u - α_u,min)/τ + S (α_u,max - α_u),
  // S = h |∇²u| / sqrt(u) (the source bounded by α_u,max as Rosswog et al.
  // 2000 bound α), advanced exactly like the Morris & Monaghan α.
  void advance(Particles<D>& particles, const ActiveSet& active, const StepLengths& dt) const;
  double potential_energy(const Particles<D>&) const { return 0.0; }

 private:
  Settings settings_;
  ScalarArray alpha_u_effective_;
};

}  // namespace sph
