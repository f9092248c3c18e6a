#include "sph/hydro.hpp"

#include <omp.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <stdexcept>
#include <tuple>
#include <type_traits>
#include <variant>

#include "sph/lanes.hpp"
#include "sph/power.hpp"

namespace sph {

namespace {

// Which kernel values a NeighbourBatch evaluates.
enum class KernelValues {
  gradients_at_hi_and_hj,
  gradient_at_hi,
  shape_at_hi,
  shape_and_slope_at_hi
};

// The geometry of up to kSize neighbours of one particle, as arrays over the
// neighbours (padded to whole lanes with pairs that add zero): separation,
// distance, 1/r, q_i = r/h_i, q_j = r/h_j and the kernel values a pass asks
// for (`Values`: a pass fills only what it reads, so the gathers of h_j and
// the divisions it would not use are not made). Filled by vector loops; the
// kernel is evaluated in batches.
template <int D, KernelValues Values>
class NeighbourBatch {
 public:
  static constexpr int kSize = Kernel::kBatch;
  static constexpr bool kBothGradients = Values == KernelValues::gradients_at_hi_and_hj;
  static constexpr bool kShape =
      Values == KernelValues::shape_at_hi || Values == KernelValues::shape_and_slope_at_hi;
  static constexpr bool kSlope = Values == KernelValues::shape_and_slope_at_hi;
  alignas(64) double dx[D][kSize];
  alignas(64) double r[kSize], r_inv[kSize], qi[kSize], qj[kSize], dwi[kSize], dwj[kSize];
  alignas(64) double gj[kSize];       // σ / h_j^(D+1), with both gradients: turns dw/dq into dW/dr
  alignas(64) double wi[kSize];       // w(q_i), for the sums of W rather than ∇W
                                      // (and dwi = w'(q_i) with them, for ∂W/∂h)
  alignas(64) std::int32_t j[kSize];  // the neighbour; a padding pair has j = i

  NeighbourBatch(const Domain<D>& domain, const Kernel& kernel, const double* position,
                 const double* h_inv)
      : image_(domain), kernel_(kernel), position_(position), h_inv_(h_inv) {}

  // For each run of up to kSize neighbours in row k of `list` (particle i):
  // fills the batch, then calls group(base) for each kLanes of them.
  template <class Group>
  void for_each_group(const NeighbourList& list, Eigen::Index k, Eigen::Index i, Group&& group) {
    const std::int64_t row_begin = list.offset[k], row_end = list.offset[k + 1];
    for (std::int64_t start = row_begin; start < row_end; start += kSize) {
      const int len = static_cast<int>(std::min<std::int64_t>(kSize, row_end - start));
      fill(i, list.index.data() + start, len);
      for (int base = 0; base < padded_to_lanes(len); base += kLanes) group(base);
    }
  }

 private:
  // Neighbours index[0..n) of particle i.
  void fill(Eigen::Index i, const std::int32_t* index, int n) {
    const Vec<D> xi = Eigen::Map<const Vec<D>>(position_ + D * i);
    const double hi_inv = h_inv_[i];
    const double norm = kernel_.normalisation();
    const int padded = padded_to_lanes(n);
#pragma omp simd
    for (int s = 0; s < n; ++s) {
      const std::int32_t js = index[s];
      j[s] = js;
      double r2 = 0.0;
      for (int k = 0; k < D; ++k) {
        const double d = image_(xi[k] - position_[D * js + k], k);  // as Domain::separation
        if constexpr (!kShape) dx[k][s] = d;
        r2 += d * d;
      }
      const double rs = std::sqrt(r2);
      r[s] = rs;
      // 1/r, or 0 for coincident particles, with no division under a
      // branch (which would keep the loop from vectorising).
      if constexpr (!kShape) r_inv[s] = (rs > 0.0 ? 1.0 : 0.0) / (rs > 0.0 ? rs : 1.0);
      qi[s] = rs * hi_inv;
      if constexpr (kBothGradients) {
        const double hj_inv = h_inv_[js];
        qj[s] = rs * hj_inv;
        gj[s] = norm * power<D + 1>(hj_inv);
      }
    }
    const double beyond = 2.0 * kernel_.support();  // q of a padding pair: w = dw = 0
    for (int s = n; s < padded; ++s) {
      j[s] = static_cast<std::int32_t>(i);
      for (int k = 0; k < D; ++k) dx[k][s] = 0.0;
      r[s] = r_inv[s] = 0.0;
      qi[s] = qj[s] = beyond;
      gj[s] = 0.0;
    }
    if constexpr (kShape) {
      kernel_.w_batch(qi, wi, padded);
      if constexpr (kSlope) kernel_.dw_dq_batch(qi, dwi, padded);
    } else {
      kernel_.dw_dq_batch(qi, dwi, padded);
      if constexpr (kBothGradients) kernel_.dw_dq_batch(qj, dwj, padded);
    }
  }

  MinimumImage<D> image_;
  const Kernel& kernel_;
  const double* position_;
  const double* h_inv_;
};

// One pair's share of Brookshaw's (1985) ∇²u_i = 2 Σ_j m_j/ρ_j (u_i - u_j) F_ij,
// mF = m_j F_ij. The force loop and the gradient pass both sum it with this,
// so either gives ∇²u bit for bit.
inline double laplacian_term(double mF, double rho_j, double u_i, double u_j) {
  return mF / rho_j * (u_i - u_j);
}

// One neighbour loop with the pressure term and the given pair terms (one
// per effect, in the effect list's order; NoPairTerm for an effect that is
// off) compiled in. The geometry and the kernel come from NeighbourBatch;
// the pair terms are summed in fixed lanes (lanes.hpp). With `Laplacian`
// the loop also sums ∇²u (laplacian_term) into p.energy_laplacian, in the
// gradient pass's order, so bit for bit its values.
template <int D, bool PressureEnergy, bool Laplacian, class... Terms>
void force_loop(Particles<D>& p, const Domain<D>& domain, const Kernel& kernel,
                const NeighbourList& list, double signal_beta, const ActiveSet& active,
                const PressureEnergyFactors& pe, const Terms&... terms) {
  const Eigen::Index rows = active.size();
  const double approach_factor = std::max(2.0, 0.5 * signal_beta);
  // Per-particle factors computed once, not once per pair: 1/h and
  // P/(Ω ρ²) (the pair loop then has a single division, 1/r).
  const ScalarArray h_inv = p.smoothing_length.cwiseInverse();
  const ScalarArray A = PressureEnergy
                            ? ScalarArray()
                            : ScalarArray(p.pressure.cwiseQuotient(
                                  p.omega.cwiseProduct(p.density).cwiseProduct(p.density)));
  const double* velocity = p.velocity.data();
  const double* B = pe.weight;  // pressure-energy: q_i / P̄_i and G_i
  const double* G = pe.h_term;
  const double gm1 = pe.gamma_minus_1;
#pragma omp parallel
  {
    NeighbourBatch<D, KernelValues::gradients_at_hi_and_hj> batch(domain, kernel, p.position.data(),
                                                                  h_inv.data());
#pragma omp for schedule(dynamic, 64)
    for (Eigen::Index k = 0; k < rows; ++k) {
      const Eigen::Index i = active.index(k);  // row k of the list
      const Vec<D> vi = p.velocity.col(i);
      // σ / h_i^(D+1): turns dw/dq into dW/dr (NeighbourBatch makes h_j's).
      const double gi = kernel.normalisation() * power<D + 1>(h_inv[i]);
      const double rhoi = p.density[i];
      const double Ai = PressureEnergy ? 0.0 : A[i];
      const double ci = p.sound_speed[i];
      const double ui = p.internal_energy[i];
      const double Pi = p.pressure[i];
      double Bi = 0.0, Gi = 0.0, qi = 0.0;
      if constexpr (PressureEnergy) {
        Bi = B[i];
        Gi = G[i];
        qi = gm1 * ui;
      }
      std::tuple<Terms...> local(terms...);
      std::apply([&](auto&... term) { (term.begin(i), ...); }, local);
      std::array<Lanes, D> acc{};
      Lanes du{}, vsig, laplacian{};
      vsig.fill(ci);
      batch.for_each_group(list, k, i, [&](int base) {
#pragma omp simd
        for (int l = 0; l < kLanes; ++l) {
          const int s = base + l;
          // A padding pair: j = i, dw = 0 and dx = 0, so every term is zero.
          const std::int32_t j = batch.j[s];
          const double r = batch.r[s], r_inv = batch.r_inv[s];
          // (dW/dr)/r at h_i and at h_j: ∇_i W = F dx.
          const double Fi = gi * batch.dwi[s] * r_inv;
          const double Fj = batch.gj[s] * batch.dwj[s] * r_inv;
          const double mj = p.mass[j];
          double vdotr = 0.0;
          for (int d = 0; d < D; ++d) vdotr += (vi[d] - velocity[D * j + d]) * batch.dx[d][s];
          const double cj = p.sound_speed[j];
          // Pressure pair term and the matching energy term.
          double along, e;
          if constexpr (PressureEnergy) {
            const double ti = Bi * (gm1 * p.internal_energy[j] - Gi) * Fi;
            along = mj * (ti + B[j] * (qi - G[j]) * Fj);
            e = mj * ti * vdotr;
          } else {
            along = mj * (Ai * Fi + A[j] * Fj);
            e = mj * Ai * Fi * vdotr;
          }
          const double w = vdotr * r_inv;
          const double approach = w < 0.0 ? -w : 0.0;
          const double v = 0.5 * (ci + cj) + approach_factor * approach;
          vsig[l] = v > vsig[l] ? v : vsig[l];
          const Pair pair{j,
                          r,
                          Fi,
                          Fj,
                          mj,
                          rhoi,
                          p.density[j],
                          ci,
                          cj,
                          ui,
                          p.internal_energy[j],
                          Pi,
                          p.pressure[j],
                          vdotr,
                          approach};
          std::apply([&](const auto&... term) { (term.add(pair, along, e), ...); }, local);
          for (int d = 0; d < D; ++d) acc[d][l] -= along * batch.dx[d][s];
          du[l] += e;
          if constexpr (Laplacian)
            laplacian[l] += laplacian_term(mj * Fi, p.density[j], ui, p.internal_energy[j]);
        }
      });
      for (int d = 0; d < D; ++d) p.acceleration(d, i) = sum_lanes(acc[d]);
      p.du_dt[i] = sum_lanes(du);
      p.signal_velocity[i] = max_lanes(vsig);
      if constexpr (Laplacian) p.energy_laplacian[i] = 2.0 * sum_lanes(laplacian);
    }
  }
}

// ∇·v, |∇×v| (when `Velocity`) and, when asked, Σ m F v_ij dxᵀ (for the
// shear S) and ∇²u, summed in fixed lanes over NeighbourBatch geometry.
template <int D, bool Velocity, bool Limiter, bool Laplacian>
void gradient_loop(Particles<D>& p, const Domain<D>& domain, const Kernel& kernel,
                   const NeighbourList& list, const ActiveSet& rows, const ScalarArray& h_inv,
                   ScalarArray& shear_squared) {
  const double* velocity = p.velocity.data();
#pragma omp parallel
  {
    NeighbourBatch<D, KernelValues::gradient_at_hi> batch(domain, kernel, p.position.data(),
                                                          h_inv.data());
#pragma omp for schedule(dynamic, 64)
    for (Eigen::Index k = 0; k < rows.size(); ++k) {
      const Eigen::Index i = rows.index(k);  // row k of the list
      const Vec<D> vi = p.velocity.col(i);
      const double hi_inv = h_inv[i];
      const double gi = kernel.normalisation() * power<D + 1>(hi_inv);
      const double ui = p.internal_energy[i];
      Lanes div{}, laplacian{};
      std::array<Lanes, 3> curl{};
      std::array<Lanes, D * D> gradient{};  // Σ m F (v_ij)_a dx_b, a-major
      batch.for_each_group(list, k, i, [&](int base) {
#pragma omp simd
        for (int l = 0; l < kLanes; ++l) {
          const int s = base + l;
          const std::int32_t j = batch.j[s];  // padding: j = i, F = 0
          const double mF = p.mass[j] * (gi * batch.dwi[s] * batch.r_inv[s]);
          double v[3] = {0.0, 0.0, 0.0}, x[3] = {0.0, 0.0, 0.0};
          if constexpr (Velocity) {
            for (int d = 0; d < D; ++d) {
              v[d] = vi[d] - velocity[D * j + d];
              x[d] = batch.dx[d][s];
            }
          }
          // Without `Velocity`: ∇²u alone. A run then sums it in the force
          // pass instead (GradientRequest::laplacian_only); this serves
          // callers of compute_velocity_gradients.
          if constexpr (Velocity && Limiter) {
            // The whole matrix: ∇·v and ∇×v are its trace and antisymmetric
            // part (taken after the sums), so they add no accumulators.
            for (int a = 0; a < D; ++a)
              for (int b = 0; b < D; ++b) gradient[a * D + b][l] += mF * v[a] * x[b];
          } else if constexpr (Velocity) {
            double vdotr = 0.0;
            for (int d = 0; d < D; ++d) vdotr += v[d] * x[d];
            div[l] += mF * vdotr;
            if constexpr (D >= 2) {
              curl[0][l] += mF * (v[1] * x[2] - v[2] * x[1]);
              curl[1][l] += mF * (v[2] * x[0] - v[0] * x[2]);
              curl[2][l] += mF * (v[0] * x[1] - v[1] * x[0]);
            }
          }
          if constexpr (Laplacian)
            laplacian[l] += laplacian_term(mF, p.density[j], ui, p.internal_energy[j]);
        }
      });
      const double norm = 1.0 / (p.omega[i] * p.density[i]);
      if constexpr (Velocity && Limiter) {
        // ∂v_a/∂x_b = -norm Σ m F (v_ij)_a dx_b: its trace, the curl from
        // its antisymmetric part, and the traceless symmetric part S.
        Eigen::Matrix<double, D, D> V;
        for (int a = 0; a < D; ++a)
          for (int b = 0; b < D; ++b) V(a, b) = -norm * sum_lanes(gradient[a * D + b]);
        p.velocity_divergence[i] = V.trace();
        Eigen::Vector3d c = Eigen::Vector3d::Zero();
        if constexpr (D == 2) c[2] = V(1, 0) - V(0, 1);
        if constexpr (D == 3)
          c = Eigen::Vector3d(V(2, 1) - V(1, 2), V(0, 2) - V(2, 0), V(1, 0) - V(0, 1));
        p.velocity_curl[i] = c.norm();
        Eigen::Matrix<double, D, D> S = 0.5 * (V + V.transpose());
        S.diagonal().array() -= V.trace() / D;
        shear_squared[i] = S.squaredNorm();
      } else if constexpr (Velocity) {
        p.velocity_divergence[i] = -norm * sum_lanes(div);
        const Eigen::Vector3d c(sum_lanes(curl[0]), sum_lanes(curl[1]), sum_lanes(curl[2]));
        p.velocity_curl[i] = norm * c.norm();
      }
      if constexpr (Laplacian) p.energy_laplacian[i] = 2.0 * sum_lanes(laplacian);
    }
  }
}

}  // namespace

template <int D>
void compute_forces(Particles<D>& p, const Domain<D>& domain, const Kernel& kernel,
                    const NeighbourList& list, double signal_beta, const PairTermSet<D>& pair_terms,
                    const ActiveSet* active, const PressureEnergyFactors* pressure_energy,
                    bool energy_laplacian) {
  const ActiveSet rows = active ? *active : ActiveSet::all(p.size());
  if (energy_laplacian) p.energy_laplacian.resize(p.size());
  // One instantiation per combination of the effects' pair terms, the
  // formulation and the ∇²u sum, chosen here once per pass. ∇²u is only
  // the conductivity switch's source, so only loops with its pair term
  // are instantiated with it.
  std::apply(
      [&](const auto&... variants) {
        std::visit(
            [&](const auto&... terms) {
              constexpr bool switched =
                  (std::is_same_v<std::decay_t<decltype(terms)>, SwitchedConductivityPairTerm> ||
                   ...);
              auto run = [&](auto laplacian) {
                constexpr bool with_laplacian = decltype(laplacian)::value;
                if (pressure_energy)
                  force_loop<D, true, with_laplacian>(p, domain, kernel, list, signal_beta, rows,
                                                      *pressure_energy, terms...);
                else
                  force_loop<D, false, with_laplacian>(p, domain, kernel, list, signal_beta, rows,
                                                       PressureEnergyFactors{}, terms...);
              };
              if constexpr (switched) {
                if (energy_laplacian)
                  run(std::true_type{});
                else
                  run(std::false_type{});
              } else {
                if (energy_laplacian)
                  throw std::logic_error(
                      "the force pass sums ∇²u only for the conductivity switch");
                run(std::false_type{});
              }
            },
            variants...);
      },
      pair_terms);
}

template <int D>
void compute_pressure_sums(Particles<D>& p, const Domain<D>& domain, const Kernel& kernel,
                           const NeighbourList& list, double gamma, ScalarArray& weight,
                           ScalarArray& h_term) {
  const Eigen::Index n = p.size();
  const double gm1 = gamma - 1.0;
  const ScalarArray h_inv = p.smoothing_length.cwiseInverse();
  const ScalarArray mq = gm1 * p.mass.cwiseProduct(p.internal_energy);  // (γ-1) m u
  weight.resize(n);
  h_term.resize(n);
  const double w0 = kernel.w(0.0);
#pragma omp parallel
  {
    NeighbourBatch<D, KernelValues::shape_and_slope_at_hi> batch(domain, kernel, p.position.data(),
                                                                 h_inv.data());
#pragma omp for schedule(dynamic, 64)
    for (Eigen::Index i = 0; i < n; ++i) {
      Lanes sum{}, slope{};  // Σ (γ-1) m_j u_j w(q) and Σ (γ-1) m_j u_j (D w + q w')
      batch.for_each_group(list, i, i, [&](int base) {
#pragma omp simd
        for (int l = 0; l < kLanes; ++l) {
          const int s = base + l;
          const std::int32_t j = batch.j[s];  // padding: j = i, w = w' = 0
          sum[l] += mq[j] * batch.wi[s];
          slope[l] += mq[j] * (D * batch.wi[s] + batch.qi[s] * batch.dwi[s]);
        }
      });
      const double norm = kernel.normalisation() * power<D>(h_inv[i]);
      const double P_bar = norm * (mq[i] * w0 + sum_lanes(sum));
      const double dP_dh = -norm * h_inv[i] * (D * mq[i] * w0 + sum_lanes(slope));
      p.pressure[i] = P_bar;
      weight[i] = P_bar > 0.0 ? gm1 * p.internal_energy[i] / P_bar : 0.0;
      h_term[i] = p.smoothing_length[i] * dP_dh / (D * p.density[i] * p.omega[i]);
    }
  }
}

template <int D>
void compute_velocity_gradients(Particles<D>& p, const Domain<D>& domain, const Kernel& kernel,
                                const NeighbourList& list, const GradientRequest& request,
                                const ActiveSet* active, const std::function<void()>& after_sums) {
  const Eigen::Index n = p.size();
  const ActiveSet rows = active ? *active : ActiveSet::all(n);
  // ∇·v and ∇×v only when something reads them (the viscosity's limiters and
  // switches, individual steps' density prediction): otherwise they are not
  // computed, and a snapshot does not hold them.
  const bool velocity = request.velocity_gradients || request.cullen_dehnen_limiter;
  if (velocity) {
    p.velocity_divergence.resize(n);
    p.velocity_curl.resize(n);
  } else {
    p.velocity_divergence.resize(0);
    p.velocity_curl.resize(0);
  }
  ScalarArray shear_squared;
  if (request.cullen_dehnen_limiter) shear_squared.resize(n);
  if (request.energy_laplacian) p.energy_laplacian.resize(n);
  const ScalarArray h_inv = p.smoothing_length.cwiseInverse();
  // One instantiation per choice of the optional sums: no branch in the lanes.
  auto run = [&](auto velocity_sums, auto limiter, auto laplacian) {
    gradient_loop<D, decltype(velocity_sums)::value, decltype(limiter)::value,
                  decltype(laplacian)::value>(p, domain, kernel, list, rows, h_inv, shear_squared);
  };
  using Yes = std::true_type;
  using No = std::false_type;
  auto with_laplacian = [&](auto velocity_sums, auto limiter) {
    if (request.energy_laplacian)
      run(velocity_sums, limiter, Yes{});
    else
      run(velocity_sums, limiter, No{});
  };
  if (!velocity)
    run(No{}, No{}, Yes{});  // any() holds: the Laplacian is asked for
  else if (request.cullen_dehnen_limiter)
    with_laplacian(Yes{}, Yes{});
  else
    with_laplacian(Yes{}, No{});
  // A distributed run refreshes its halo's divergences here: the limiter
  // below reads the neighbours' signs.
  if (after_sums) after_sums();
  if (!request.cullen_dehnen_limiter) return;
  // Cullen & Dehnen (2010) eq. 18: ξ_i = |2(1-R_i)⁴ ∇·v_i|² / (|2(1-R_i)⁴ ∇·v_i|² + S_i:S_i),
  // R_i = Σ_j sign(∇·v_j) m_j W_ij / ρ_i (self included): near 1 where all
  // neighbours converge (a shock), so shear flows alone do not raise α.
  p.viscosity_limiter.resize(n);
  const double w0 = kernel.w(0.0);
  // sign(∇·v_j) m_j, one array for the loop to gather instead of two.
  const ScalarArray signed_mass = (p.velocity_divergence.array() < 0.0).select(-p.mass, p.mass);
#pragma omp parallel
  {
    NeighbourBatch<D, KernelValues::shape_at_hi> batch(domain, kernel, p.position.data(),
                                                       h_inv.data());
#pragma omp for schedule(dynamic, 64)
    for (Eigen::Index k = 0; k < rows.size(); ++k) {
      const Eigen::Index i = rows.index(k);
      Lanes sum{};  // Σ_j sign(∇·v_j) m_j w(q_ij)
      batch.for_each_group(list, k, i, [&](int base) {
#pragma omp simd
        for (int l = 0; l < kLanes; ++l) {
          const int s = base + l;
          const std::int32_t j = batch.j[s];  // padding: j = i, w = 0
          sum[l] += signed_mass[j] * batch.wi[s];
        }
      });
      const double norm = kernel.normalisation() * power<D>(h_inv[i]);
      const double R = norm * (signed_mass[i] * w0 + sum_lanes(sum)) / p.density[i];
      const double weight = 2.0 * power<4>(1.0 - R) * p.velocity_divergence[i];
      const double numerator = weight * weight;
      const double denominator = numerator + shear_squared[i];
      p.viscosity_limiter[i] = denominator > 0.0 ? numerator / denominator : 0.0;
    }
  }
}

#define SPH_INSTANTIATE(D)                                                                    \
  template void compute_forces<D>(Particles<D>&, const Domain<D>&, const Kernel&,             \
                                  const NeighbourList&, double, const PairTermSet<D>&,        \
                                  const ActiveSet*, const PressureEnergyFactors*, bool);      \
  template void compute_pressure_sums<D>(Particles<D>&, const Domain<D>&, const Kernel&,      \
                                         const NeighbourList&, double, ScalarArray&,          \
                                         ScalarArray&);                                       \
  template void compute_velocity_gradients<D>(Particles<D>&, const Domain<D>&, const Kernel&, \
                                              const NeighbourList&, const GradientRequest&,   \
                                              const ActiveSet*, const std::function<void()>&);
SPH_INSTANTIATE(1)
SPH_INSTANTIATE(2)
SPH_INSTANTIATE(3)
#undef SPH_INSTANTIATE

}  // namespace sph
