#include "sph/density.hpp"

#include <omp.h>

#include <algorithm>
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
enum class Outcome { converged, no_root, not_converged };

struct Candidate {
  double r;
  double m;
  std::int32_t j;
};

// Gather radius / support: h changes by well under this between steps.
constexpr double kGatherMargin = 1.05;
// Cell side / smallest gather radius: cells of half the radius (5^D of them
// searched) visit fewer candidates than 3^D cells of the full radius.
constexpr double kCellFraction = 0.5;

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
  cells.for_each_candidate(xi, radius, [&](std::int32_t j, const double* xj) {
    const double r2 = domain.separation(xi, Eigen::Map<const Vec<D>>(xj)).squaredNorm();
    if (r2 < r2_max && j != i) out.push_back({std::sqrt(r2), p.mass[j], j});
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
  // Gather a little beyond the support so that the small changes of h from
  // one step to the next need no new search; search again when h outgrows it.
  double radius = std::min(cells.radius_limit(), kGatherMargin * support * h);
  gather(cells, p, domain, i, radius, candidates);

  for (int it = 1; it <= settings.max_iterations; ++it) {
    result.iterations = it;
    if (support * h > radius) {
      radius = std::min(cells.radius_limit(), kGatherMargin * support * h);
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
    // A step past the limit does not show the root is beyond it: try the
    // limit itself first, and give up only if f < 0 there too.
    if (h_next > h_limit && h < h_limit) h_next = h_limit;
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
                                  const DensitySettings& settings, CellList<D>& cells,
                                  NeighbourList* gathered, const ActiveSet* active_set) {
  DensityStatistics stats;
  const Eigen::Index n_all = p.size();
  if (n_all == 0) return stats;
  const ActiveSet active = active_set ? *active_set : ActiveSet::all(n_all);
  const Eigen::Index n = active.size();  // rows: active.index(k) is the particle
  const double support = kernel.support();
  const Vec<D> box = domain.size();
  // No smoothing length may exceed the box: beyond that a particle is
  // isolated (open axes) or would see itself (periodic axes).
  double h_limit = std::numeric_limits<double>::infinity();
  for (int k = 0; k < D; ++k)
    h_limit = std::min(h_limit, (domain.periodic(k) ? 0.5 : 4.0) * box[k] / support);

  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Index i = active.index(k);
    if (!(p.smoothing_length[i] > 0.0) || !std::isfinite(p.smoothing_length[i])) {
      // Start from the mean spacing when no guess is given.
      p.smoothing_length[i] =
          settings.eta * std::pow(box.prod() / static_cast<double>(n_all), 1.0 / D);
    }
    p.smoothing_length[i] = std::min(p.smoothing_length[i], 0.999 * h_limit);
  }

  // Cells sized for the smallest support; particles with a larger h search
  // more cells (CellList::for_each_candidate with a radius), so none is missed
  // and the list needs no rebuild when h grows.
  cells.build(p.position, domain,
              kCellFraction * kGatherMargin * support * p.smoothing_length.minCoeff());

  // Each thread keeps the gather lists (r < H h_i at the final h) of the
  // particles it solved; they are assembled in particle order afterwards, so
  // the result does not depend on the thread count.
  std::vector<ParticleResult> results(n);
  std::vector<std::vector<std::int32_t>> thread_lists(omp_get_max_threads());
  std::vector<std::int64_t> list_start(gathered ? n : 0);
  std::vector<int> list_thread(gathered ? n : 0);
  std::vector<std::int32_t> list_count(gathered ? n : 0);
#pragma omp parallel
  {
    std::vector<Candidate> candidates;
    std::vector<std::int32_t>& own = thread_lists[omp_get_thread_num()];
    own.clear();
#pragma omp for schedule(dynamic, 64)
    for (Eigen::Index i = 0; i < n; ++i) {  // row i: particle active.index(i)
      results[i] =
          solve_particle(cells, p, domain, kernel, settings, active.index(i), h_limit, candidates);
      if (gathered) {
        list_thread[i] = omp_get_thread_num();
        list_start[i] = static_cast<std::int64_t>(own.size());
        const double reach = support * results[i].h;
        for (const Candidate& c : candidates)
          if (c.r < reach) own.push_back(c.j);
        std::sort(own.begin() + list_start[i], own.end());
        list_count[i] = static_cast<std::int32_t>(own.size() - list_start[i]);
      }
    }
  }
  if (gathered) {
    gathered->offset.assign(n + 1, 0);
    for (Eigen::Index i = 0; i < n; ++i)
      gathered->offset[i + 1] = gathered->offset[i] + list_count[i];
    gathered->index.resize(gathered->offset[n]);
#pragma omp parallel for schedule(static)
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto& own = thread_lists[list_thread[i]];
      std::copy(own.begin() + list_start[i], own.begin() + list_start[i] + list_count[i],
                gathered->index.begin() + gathered->offset[i]);
    }
  }
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Index i = active.index(k);
    const ParticleResult& r = results[k];
    stats.iterations += r.iterations;
    stats.kernel_evaluations += r.evaluations;
    if (r.outcome == Outcome::converged) {
      p.smoothing_length[i] = r.h;
      p.density[i] = r.rho;
      p.omega[i] = r.omega;
      continue;
    }
    std::ostringstream why;  // only on failure: a stream costs microseconds
    why.precision(10);
    switch (r.outcome) {
      case Outcome::converged:
        break;
      case Outcome::no_root:
        why << "smoothing length of particle " << p.id[i] << " (index " << i << ") at "
            << describe_position<D>(p.position.col(i)) << " cannot be found: it has too few "
            << "neighbours (h would exceed " << h_limit << ", the limit the box allows: "
            << "on a periodic axis the support H h must fit in half the box; last bracket [" << r.lo
            << ", " << r.hi << "]). Either the particle is isolated, or the box is too "
            << "small across for this many neighbours: use more particles or a smaller "
            << "kernel.eta.";
        throw DensityError(why.str());
      case Outcome::not_converged:
        why << "smoothing length of particle " << p.id[i] << " (index " << i << ") at "
            << describe_position<D>(p.position.col(i)) << " did not converge in "
            << settings.max_iterations << " iterations (last h " << r.h << ", bracket [" << r.lo
            << ", " << r.hi << "]); raise density.max_iterations or check the "
            << "particle distribution";
        throw DensityError(why.str());
    }
  }
  return stats;
}

template DensityStatistics compute_density<1>(Particles<1>&, const Domain<1>&, const Kernel&,
                                              const DensitySettings&, CellList<1>&, NeighbourList*,
                                              const ActiveSet*);
template DensityStatistics compute_density<2>(Particles<2>&, const Domain<2>&, const Kernel&,
                                              const DensitySettings&, CellList<2>&, NeighbourList*,
                                              const ActiveSet*);
template DensityStatistics compute_density<3>(Particles<3>&, const Domain<3>&, const Kernel&,
                                              const DensitySettings&, CellList<3>&, NeighbourList*,
                                              const ActiveSet*);

}  // namespace sph
