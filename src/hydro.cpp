#include "sph/hydro.hpp"

#include <omp.h>

#include <Eigen/Geometry>
#include <cmath>
#include <tuple>
#include <variant>

namespace sph {

namespace {

// One neighbour loop with the pressure term and the given pair terms (one
// per effect, in the effect list's order; NoPairTerm for an effect that is
// off) compiled in.
template <int D, class... Terms>
void force_loop(Particles<D>& p, const Domain<D>& domain, const Kernel& kernel,
                const NeighbourList& list, double signal_beta, const ActiveSet& active,
                const Terms&... terms) {
  const Eigen::Index n = p.size();
  const Eigen::Index rows = active.size();
  const double approach_factor = std::max(2.0, 0.5 * signal_beta);
  // Per-particle factors computed once, not once per pair: 1/h and
  // P/(Ω ρ²) (the pair loop then has a single division, 1/r).
  const ScalarArray h_inv = p.smoothing_length.cwiseInverse();
  // σ / h^(D+1): turns dw/dq into dW/dr (a pow per pair would cost more than
  // the rest of the pair term).
  ScalarArray g(n);
  for (Eigen::Index i = 0; i < n; ++i) g[i] = kernel.normalisation() * std::pow(h_inv[i], D + 1);
  const ScalarArray A =
      p.pressure.cwiseQuotient(p.omega.cwiseProduct(p.density).cwiseProduct(p.density));
#pragma omp parallel for schedule(dynamic, 64)
  for (Eigen::Index k = 0; k < rows; ++k) {
    const Eigen::Index i = active.index(k);  // row k of the list
    const Vec<D> xi = p.position.col(i);
    const Vec<D> vi = p.velocity.col(i);
    const double hi_inv = h_inv[i];
    const double gi = g[i];
    const double rhoi = p.density[i];
    const double Ai = A[i];
    const double ci = p.sound_speed[i];
    const double ui = p.internal_energy[i];
    const double Pi = p.pressure[i];
    std::tuple<Terms...> local(terms...);
    std::apply([&](auto&... term) { (term.begin(i), ...); }, local);
    Vec<D> acc = Vec<D>::Zero();
    double du = 0.0;
    double vsig_max = ci;
    for (std::int64_t s = list.offset[k]; s < list.offset[k + 1]; ++s) {
      const std::int32_t j = list.index[s];
      const Vec<D> dx = domain.separation(xi, p.position.col(j));
      const double r = dx.norm();
      const double r_inv = r > 0.0 ? 1.0 / r : 0.0;
      // (dW/dr)/r at h_i and at h_j: ∇_i W = F dx.
      const double Fi = gi * kernel.dw_dq(r * hi_inv) * r_inv;
      const double Fj = g[j] * kernel.dw_dq(r * h_inv[j]) * r_inv;
      const double mj = p.mass[j];
      const Vec<D> vij = vi - p.velocity.col(j);
      const double vdotr = vij.dot(dx);
      const double cj = p.sound_speed[j];
      // Pressure pair term and the matching energy term.
      acc -= (mj * (Ai * Fi + A[j] * Fj)) * dx;
      du += mj * Ai * Fi * vdotr;
      const double w = vdotr * r_inv;
      const double approach = w < 0.0 ? -w : 0.0;
      vsig_max = std::max(vsig_max, 0.5 * (ci + cj) + approach_factor * approach);
      const Pair<D> pair{j,     dx,
                         r,     Fi,
                         Fj,    mj,
                         rhoi,  p.density[j],
                         ci,    cj,
                         ui,    p.internal_energy[j],
                         Pi,    p.pressure[j],
                         vdotr, approach};
      std::apply([&](const auto&... term) { (term.add(pair, acc, du), ...); }, local);
    }
    p.acceleration.col(i) = acc;
    p.du_dt[i] = du;
    p.signal_velocity[i] = vsig_max;
  }
}

}  // namespace

template <int D>
void compute_forces(Particles<D>& p, const Domain<D>& domain, const Kernel& kernel,
                    const NeighbourList& list, double signal_beta, const PairTermSet<D>& pair_terms,
                    const ActiveSet* active) {
  const ActiveSet rows = active ? *active : ActiveSet::all(p.size());
  // One instantiation per combination of the effects' pair terms, chosen
  // here once per pass.
  std::apply(
      [&](const auto&... variants) {
        std::visit(
            [&](const auto&... terms) {
              force_loop<D>(p, domain, kernel, list, signal_beta, rows, terms...);
            },
            variants...);
      },
      pair_terms);
}

template <int D>
void compute_velocity_gradients(Particles<D>& p, const Domain<D>& domain, const Kernel& kernel,
                                const NeighbourList& list, const GradientRequest& request,
                                const ActiveSet* active) {
  const Eigen::Index n = p.size();
  const ActiveSet rows = active ? *active : ActiveSet::all(n);
  p.velocity_divergence.resize(n);
  p.velocity_curl.resize(n);
  ScalarArray shear_squared;
  if (request.cullen_dehnen_limiter) shear_squared.resize(n);
  if (request.energy_laplacian) p.energy_laplacian.resize(n);
#pragma omp parallel for schedule(dynamic, 64)
  for (Eigen::Index k = 0; k < rows.size(); ++k) {
    const Eigen::Index i = rows.index(k);  // row k of the list
    const Vec<D> xi = p.position.col(i);
    const Vec<D> vi = p.velocity.col(i);
    const double hi_inv = 1.0 / p.smoothing_length[i];
    const double ui = p.internal_energy[i];
    double div = 0.0, laplacian = 0.0;
    Eigen::Vector3d curl = Eigen::Vector3d::Zero();
    Eigen::Matrix<double, D, D> gradient = Eigen::Matrix<double, D, D>::Zero();  // Σ m F v_ij dxᵀ
    for (std::int64_t s = list.offset[k]; s < list.offset[k + 1]; ++s) {
      const std::int32_t j = list.index[s];
      const Vec<D> dx = domain.separation(xi, p.position.col(j));
      const double F = kernel.gradient_factor(dx.norm(), hi_inv);
      const Vec<D> vij = vi - p.velocity.col(j);
      div += p.mass[j] * F * vij.dot(dx);
      if constexpr (D >= 2) {
        Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
        a.head<D>() = vij;
        b.head<D>() = dx;
        curl += p.mass[j] * F * a.cross(b);
      }
      if (request.cullen_dehnen_limiter)
        gradient.noalias() += (p.mass[j] * F) * vij * dx.transpose();
      // Brookshaw (1985): ∇²u_i = 2 Σ_j m_j/ρ_j (u_i - u_j) F_ij.
      if (request.energy_laplacian)
        laplacian += p.mass[j] / p.density[j] * (ui - p.internal_energy[j]) * F;
    }
    const double norm = 1.0 / (p.omega[i] * p.density[i]);
    p.velocity_divergence[i] = -norm * div;
    p.velocity_curl[i] = norm * curl.norm();
    if (request.cullen_dehnen_limiter) {
      // Traceless symmetric part of ∂v_a/∂x_b = -norm Σ m F (v_ij)_a dx_b.
      const Eigen::Matrix<double, D, D> V = -norm * gradient;
      Eigen::Matrix<double, D, D> S = 0.5 * (V + V.transpose());
      S.diagonal().array() -= V.trace() / D;
      shear_squared[i] = S.squaredNorm();
    }
    if (request.energy_laplacian) p.energy_laplacian[i] = 2.0 * laplacian;
  }
  if (!request.cullen_dehnen_limiter) return;
  // Cullen & Dehnen (2010) eq. 18: ξ_i = |2(1-R_i)⁴ ∇·v_i|² / (|2(1-R_i)⁴ ∇·v_i|² + S_i:S_i),
  // R_i = Σ_j sign(∇·v_j) m_j W_ij / ρ_i (self included): near 1 where all
  // neighbours converge (a shock), so shear flows alone do not raise α.
  p.viscosity_limiter.resize(n);
#pragma omp parallel for schedule(dynamic, 64)
  for (Eigen::Index k = 0; k < rows.size(); ++k) {
    const Eigen::Index i = rows.index(k);
    const Vec<D> xi = p.position.col(i);
    const double hi_inv = 1.0 / p.smoothing_length[i];
    auto sign = [&](Eigen::Index k) { return p.velocity_divergence[k] < 0.0 ? -1.0 : 1.0; };
    double W, dW;
    kernel.density_terms(0.0, hi_inv, W, dW);
    double R = sign(i) * p.mass[i] * W;
    for (std::int64_t s = list.offset[k]; s < list.offset[k + 1]; ++s) {
      const std::int32_t j = list.index[s];
      kernel.density_terms(domain.separation(xi, p.position.col(j)).norm(), hi_inv, W, dW);
      R += sign(j) * p.mass[j] * W;
    }
    R /= p.density[i];
    const double weight = 2.0 * std::pow(1.0 - R, 4) * p.velocity_divergence[i];
    const double numerator = weight * weight;
    const double denominator = numerator + shear_squared[i];
    p.viscosity_limiter[i] = denominator > 0.0 ? numerator / denominator : 0.0;
  }
}

#define SPH_INSTANTIATE(D)                                                                    \
  template void compute_forces<D>(Particles<D>&, const Domain<D>&, const Kernel&,             \
                                  const NeighbourList&, double, const PairTermSet<D>&,        \
                                  const ActiveSet*);                                          \
  template void compute_velocity_gradients<D>(Particles<D>&, const Domain<D>&, const Kernel&, \
                                              const NeighbourList&, const GradientRequest&,   \
                                              const ActiveSet*);
SPH_INSTANTIATE(1)
SPH_INSTANTIATE(2)
SPH_INSTANTIATE(3)
#undef SPH_INSTANTIATE

}  // namespace sph
