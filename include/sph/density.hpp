// Density by summation with adaptive smoothing lengths (grad-h SPH,
// Price 2012, J. Comput. Phys. 231, 759, section 4.2):
//   rho_i = Σ_j m_j W(r_ij, h_i)   (self term included)
//   h_i   = eta (m_i / rho_i)^(1/D)
// solved per particle by Newton–Raphson on f(h) = rho(h) - m_i (eta/h)^D,
// safeguarded by bisection: rho(h) h^D grows monotonically with h, so the sign
// of f brackets the unique root. Also stores the grad-h term
//   Omega_i = 1 + h_i / (D rho_i) Σ_j m_j ∂W(r_ij, h_i)/∂h_i.
// No neighbour is missed when h grows: the cell list is queried with each
// particle's own radius, so a larger h searches more cells.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sph/active_set.hpp"
#include "sph/domain.hpp"
#include "sph/kernel.hpp"
#include "sph/neighbours.hpp"
#include "sph/particles.hpp"

namespace sph {

// What the kernel sum smooths and the pressure force is built from:
//  - density_energy: ρ_i = Σ m_j W_ij, P_i = P(ρ_i, u_i) (Price 2012);
//  - pressure_energy: P̄_i = Σ (γ-1) m_j u_j W_ij as well, and the force from
//    P̄ (Hopkins 2013, MNRAS 428, 2840): the pressure stays smooth across a
//    contact discontinuity, where ρ and u jump but P does not.
enum class Formulation { density_energy, pressure_energy };
const std::vector<std::string>& formulation_names();  // in the order of the enum

struct DensitySettings {
  double eta = 1.2;
  double tolerance = 1e-6;  // relative change in h that counts as converged
  int max_iterations = 50;
  // Candidate lists kept between passes (GatherCache): list radius / gather
  // radius - 1. 0 keeps none; the results are the same either way.
  double list_skin = 0.0;
  Formulation formulation = Formulation::density_energy;
};

// Candidate lists kept from one density pass to the next (a Verlet skin).
// At an epoch the positions are recorded; a particle's list holds every j
// within its list radius of it in those recorded positions. The list is
// reused while no j now within the particle's gather radius can have been
// outside the list radius at the epoch (triangle inequality): gather radius
// + how far any particle in the cells around it can have moved relative to
// it <= list radius. Otherwise the particle searches the cells as
// without a cache; when more than a fifth of a pass does, the next pass
// starts a new epoch. Either way a particle's candidates are taken in index
// order, so a pass gives the same results with the cache as without.
template <int D>
struct GatherCache {
  bool ready = false;  // an epoch is set
  VecArray<D> reference;
  CellList<D> reference_cells;
  std::vector<std::vector<std::int32_t>> list;  // per particle, sorted; empty until built
  std::vector<double> radius;                   // each list's radius; 0 before it is built
  // Over the cache's life: particles served by a kept list, lists built,
  // particles that searched the cells, epochs started.
  std::int64_t reused = 0, built = 0, searched = 0, epochs = 0;
};

// A particle whose smoothing length cannot be found: names it and why.
class DensityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct DensityStatistics {
  std::int64_t iterations = 0;          // Newton/bisection steps over all particles
  std::int64_t kernel_evaluations = 0;  // pair evaluations over all iterations
  // The widest radius any particle took candidates from: every result depends
  // on the particles within it alone (a distributed run's halo must reach it).
  double widest_radius = 0.0;
};

// The starting h of a particle given none: eta times the mean spacing of n
// particles in the box.
template <int D>
double spacing_guess(const Domain<D>& domain, Eigen::Index n, double eta) {
  return eta * std::pow(domain.size().prod() / static_cast<double>(n), 1.0 / D);
}

// Updates smoothing_length (the initial values are the starting guesses;
// zero or negative means "guess from the particle spacing"), density and
// omega. Builds `cells` (sized for the smallest support) for the passes that
// follow. When `gathered` is given it receives each particle's gather list
// (j with r < H h_i, sorted), from which the force pass's symmetric list is
// built without a second search (symmetric_from_gathered). With `active`,
// only those particles are solved (the others keep h, rho and omega; all are
// neighbours), and row k of `gathered` belongs to active.index(k).
template <int D>
DensityStatistics compute_density(Particles<D>& particles, const Domain<D>& domain,
                                  const Kernel& kernel, const DensitySettings& settings,
                                  CellList<D>& cells, NeighbourList* gathered = nullptr,
                                  const ActiveSet* active = nullptr,
                                  GatherCache<D>* cache = nullptr);

}  // namespace sph
