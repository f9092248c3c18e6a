#include "sph/density.hpp"

#include <omp.h>

#include <limits>
#include <sstream>

namespace sph {

namespace {

template <int D>
std::string describe_position(const Vec<D>& x) {
  std::ostringstream out;
  out.precision(10);
  out << '(';
  for (int k = 0; k < D; ++k) out << (k ? ", " : "") << x[k];
  out << ')';
  return out.str();
}

// Why a particle stopped before converging.
enum class Outcome { converged, needs_wider_cells, no_root, not_converged };

struct Candidate {
  double r;
  double m;
};

struct ParticleResult {
  Outcome outcome = Outcome::converged;
  double h = 0, rho = 0, omega = 1, lo = 0, hi = 0;
  int iterations = 0;
  std::int64_t evaluations = 0;
};

template <int D>
void gather(const CellList<D>& cells, const Particles<D>& p, const Domain<D>& domain,
            Eigen::Index i, double radius, std::vector<Candidate>& out) {
  out.clear();
  const Vec<D> xi = p.position.col(i);
  const double r2_max = radius * radius;
  cells.for_each_candidate(xi, [&](std::int32_t j) {
    if (j == i) return;
    const double r2 = domain.separation(xi, p.position.col(j)).squaredNorm();
    if (r2 < r2_max) out.push_back({std::sqrt(r2), p.mass[j]});
  });
}

template <int D>
ParticleResult solve_particle(const CellList<D>& cells, const Particles<D>& p,
                              const Domain<D>& domain, const Kernel& kernel,
                              const DensitySettings& settings, Eigen::Index i, double h_limit,
                              std::vector<Candidate>& candidates) {
  const double support = kernel.support();
  const double mi = p.mass[i];
  const double target = mi * std::pow(settings.eta, D);  // rho h^D at the root
  ParticleResult result;
  double h = p.smoothing_length[i];
  double lo = 0.0, hi = std::numeric_limits<double>::infinity();
  double radius = std::min(cells.max_radius(), 1.25 * support * h);
  gather(cells, p, domain, i, radius, candidates);

  for (int it = 1; it <= settings.max_iterations; ++it) {
    result.iterations = it;
    if (support * h > radius) {
      if (radius >= cells.max_radius()) {
        result.outcome = Outcome::needs_wider_cells;
        result.h = h;
        return result;
      }
      radius = std::min(cells.max_radius(), 1.25 * support * h);
      gather(cells, p, domain, i, radius, candidates);
    }
    const double h_inv = 1.0 / h;
    double W0, dW0;
    kernel.density_terms(0.0, h_inv, W0, dW0);
    double rho = mi * W0, drho_dh = mi * dW0;
    for (const Candidate& c : candidates) {
      double W, dW;
      kernel.density_terms(c.r, h_inv, W, dW);
      rho += c.m * W;
      drho_dh += c.m * dW;
    }
    result.evaluations += static_cast<std::int64_t>(candidates.size());
    const double h_D = std::pow(h, D);
    const double f = rho - target / h_D;
    (f < 0.0 ? lo : hi) = h;
    const double df_dh = drho_dh + D * target / (h_D * h);
    double h_next = h - f / df_dh;
    // Newton only inside the bracket; otherwise bisect, or expand if unbounded.
    if (!(df_dh > 0.0) || !std::isfinite(h_next) || h_next <= lo || h_next >= hi) {
      h_next = std::isfinite(hi) ? 0.5 * (lo + hi) : 2.0 * h;
    }
    if (std::abs(h_next - h) <= settings.tolerance * h) {
      result.h = h;
      result.rho = rho;
      result.omega = 1.0 + h / (D * rho) * drho_dh;
      return result;
    }
    if (h_next > h_limit) {
      result.outcome = Outcome::no_root;
      result.h = h;
      result.lo = lo;
      result.hi = hi;
      return result;
    }
    h = h_next;
  }
  result.outcome = Outcome::not_converged;
  result.h = h;
  result.lo = lo;
  result.hi = hi;
  return result;
}

}  // namespace

template <int D>
DensityStatistics compute_density(Particles<D>& p, const Domain<D>& domain, const Kernel& kernel,
                                  const DensitySettings& settings, CellList<D>& cells) {
  DensityStatistics stats;
  const Eigen::Index n = p.size();
  if (n == 0) return stats;
  const double support = kernel.support();
  const Vec<D> box = domain.size();
  // No smoothing length may exceed the box: beyond that a particle is
  // isolated (open axes) or would see itself (periodic axes).
  double h_limit = std::numeric_limits<double>::infinity();
  for (int k = 0; k < D; ++k)
    h_limit = std::min(h_limit, (domain.periodic(k) ? 0.5 : 4.0) * box[k] / support);

  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(p.smoothing_length[i] > 0.0) || !std::isfinite(p.smoothing_length[i])) {
      // Start from the mean spacing when no guess is given.
      p.smoothing_length[i] = settings.eta * std::pow(box.prod() / static_cast<double>(n), 1.0 / D);
    }
    p.smoothing_length[i] = std::min(p.smoothing_length[i], 0.999 * h_limit);
  }

  std::vector<Eigen::Index> pending(n);
  for (Eigen::Index i = 0; i < n; ++i) pending[i] = i;
  double cell_h = p.smoothing_length.maxCoeff();
  cells.build(p.position, domain, support * cell_h * 1.1);
  ++stats.cell_rebuilds;

  std::vector<ParticleResult> results(n);
  while (!pending.empty()) {
    const auto count = static_cast<std::int64_t>(pending.size());
#pragma omp parallel
    {
      std::vector<Candidate> candidates;
#pragma omp for schedule(dynamic, 64)
      for (std::int64_t k = 0; k < count; ++k) {
        const Eigen::Index i = pending[k];
        results[i] = solve_particle(cells, p, domain, kernel, settings, i, h_limit, candidates);
      }
    }
    std::vector<Eigen::Index> wider;
    double h_needed = 0.0;
    for (Eigen::Index i : pending) {
      const ParticleResult& r = results[i];
      stats.iterations += r.iterations;
      stats.kernel_evaluations += r.evaluations;
      std::ostringstream why;
      why.precision(10);
      switch (r.outcome) {
        case Outcome::converged:
          p.smoothing_length[i] = r.h;
          p.density[i] = r.rho;
          p.omega[i] = r.omega;
          break;
        case Outcome::needs_wider_cells:
          p.smoothing_length[i] = r.h;
          wider.push_back(i);
          h_needed = std::max(h_needed, r.h);
          break;
        case Outcome::no_root:
          why << "smoothing length of particle " << p.id[i] << " (index " << i << ") at "
              << describe_position<D>(p.position.col(i)) << " cannot be found: it has too few "
              << "neighbours (h would exceed " << h_limit << ", the limit the box allows; "
              << "last bracket [" << r.lo << ", " << r.hi
              << "]). The particle is isolated: use more particles or a smaller kernel.eta.";
          throw DensityError(why.str());
        case Outcome::not_converged:
          why << "smoothing length of particle " << p.id[i] << " (index " << i << ") at "
              << describe_position<D>(p.position.col(i)) << " did not converge in "
              << settings.max_iterations << " iterations (last h " << r.h << ", bracket ["
              << r.lo << ", " << r.hi << "]); raise density.max_iterations or check the "
              << "particle distribution";
          throw DensityError(why.str());
      }
    }
    pending = std::move(wider);
    if (!pending.empty()) {
      cell_h = h_needed * 1.25;
      cells.build(p.position, domain, support * cell_h);
      ++stats.cell_rebuilds;
    }
  }
  // The force pass needs every pair within H max(h_i, h_j).
  if (support * p.smoothing_length.maxCoeff() > cells.max_radius()) {
    cells.build(p.position, domain, support * p.smoothing_length.maxCoeff());
    ++stats.cell_rebuilds;
  }
  return stats;
}

template DensityStatistics compute_density<1>(Particles<1>&, const Domain<1>&, const Kernel&,
                                              const DensitySettings&, CellList<1>&);
template DensityStatistics compute_density<2>(Particles<2>&, const Domain<2>&, const Kernel&,
                                              const DensitySettings&, CellList<2>&);
template DensityStatistics compute_density<3>(Particles<3>&, const Domain<3>&, const Kernel&,
                                              const DensitySettings&, CellList<3>&);

}  // namespace sph
