// Unit tests of the density and smoothing-length solve (include/sph/density.hpp),
// all with the cubic spline at eta = 1.2 unless a test says otherwise.
//
//   DensityLattice.*       uniform periodic lattices in 1D, 2D, 3D: rho = rho0,
//                          Omega = 1, h = eta (m / rho)^(1/D).
//   DensityJump.*          a density jump of 8 across a plane, read far from it.
//   DensityGradient.*      a linear gradient, reproduced to second order in h.
//   DensityStartGuess.*    start guesses 10× off either way converge to the
//                          same h as a good guess, also when h outgrows the
//                          cells ten times over.
//   DensityBruteForce.*    the returned rho and Omega are the all-pairs sums at
//                          the returned h, and the gather and symmetric lists
//                          are complete (no neighbour missed).
//   DensityErrors.*        non-convergence and isolated particles throw a
//                          DensityError naming the particle.
//   DensityThreads.*       1 and 2 threads give bitwise identical results.
//   DensityKeptLists.*     candidate lists kept between passes (GatherCache)
//                          give bitwise the results of a search every pass,
//                          while particles drift and a few jump further than
//                          the skin, which the guard must catch.
//
// The lattice tolerances are the quadrature error of the kernel sum on a
// lattice at this eta, a property of the kernel, not of the solver; they are
// stated next to each check with the value observed.

#include <gtest/gtest.h>
#include <omp.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "../support/reference_neighbours.hpp"
#include "sph/density.hpp"
#include "sph/domain.hpp"
#include "sph/kernel.hpp"
#include "sph/neighbours.hpp"
#include "sph/particles.hpp"
#include "sph/problems.hpp"

namespace {

using sph::Boundary;
using sph::CellList;
using sph::DensityError;
using sph::DensitySettings;
using sph::DensityStatistics;
using sph::Domain;
using sph::Kernel;
using sph::Particles;
using sph::ScalarArray;
using sph::Vec;
using sph::VecArray;

constexpr double kEta = 1.2;
constexpr double kPi = std::numbers::pi;

template <int D>
Kernel cubic() {
  return Kernel::from_name("cubic_spline", D);
}

// Equal-mass particles at `positions` giving density rho0 when spread over
// `volume`; ids start at 1000 so that an id is never mistaken for an index.
template <int D>
Particles<D> make_particles(const VecArray<D>& positions, double mass) {
  Particles<D> p(positions.cols());
  p.position = positions;
  p.mass.setConstant(mass);
  for (Eigen::Index i = 0; i < p.size(); ++i) p.id[i] = 1000 + i;
  return p;
}

template <int D>
Particles<D> uniform_lattice(const Domain<D>& domain, int per_axis, double rho0) {
  const Eigen::Matrix<int, D, 1> counts = Eigen::Matrix<int, D, 1>::Constant(per_axis);
  const VecArray<D> x = sph::regular_lattice<D>(domain.lower, domain.upper, counts);
  return make_particles<D>(x, rho0 * domain.size().prod() / static_cast<double>(x.cols()));
}

// The h relation and the cell-list contract, for every particle.
template <int D>
void expect_consistent(const Particles<D>& p, const CellList<D>& cells, const Kernel& kernel,
                       const DensitySettings& settings, double relation_tolerance) {
  double worst = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const double h_relation = settings.eta * std::pow(p.mass[i] / p.density[i], 1.0 / D);
    worst = std::max(worst, std::abs(p.smoothing_length[i] / h_relation - 1.0));
  }
  EXPECT_LT(worst, relation_tolerance) << "h = eta (m / rho)^(1/D) violated";
  // The returned cells must serve the force pass's search.
  if (p.size() > 0) {
    EXPECT_LE(kernel.support() * p.smoothing_length.maxCoeff(), cells.radius_limit());
  }
}

// The neighbour lists a pass after the density one relies on, against all
// pairs: the gather list compute_density hands back (r < H h_i) and the
// symmetric list searched in the cells it returns (r < H max(h_i, h_j)).
template <int D>
void expect_lists_complete(const Particles<D>& p, const Domain<D>& domain, const Kernel& kernel,
                           const CellList<D>& cells, const sph::NeighbourList& gathered) {
  const double H = kernel.support();
  const auto sets = [&](const sph::NeighbourList& list) {
    std::vector<std::vector<std::int32_t>> out(p.size());
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      out[i].assign(list.index.begin() + list.offset[i], list.index.begin() + list.offset[i + 1]);
      std::sort(out[i].begin(), out[i].end());
    }
    return out;
  };
  ASSERT_EQ(static_cast<Eigen::Index>(gathered.offset.size()), p.size() + 1);
  EXPECT_EQ(sets(gathered),
            sets(sph::brute_force_neighbours(p.position, p.smoothing_length, H, domain, false)));
  sph::NeighbourList symmetric;
  sph::build_symmetric_neighbours(cells, p.position, p.smoothing_length, H, domain, symmetric);
  EXPECT_EQ(sets(symmetric),
            sets(sph::brute_force_neighbours(p.position, p.smoothing_length, H, domain, true)));
}

struct Deviation {
  double rho = 0.0, omega = 0.0;
};

template <int D>
Deviation deviation_from(const Particles<D>& p, double rho0) {
  Deviation d;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    d.rho = std::max(d.rho, std::abs(p.density[i] / rho0 - 1.0));
    d.omega = std::max(d.omega, std::abs(p.omega[i] - 1.0));
  }
  return d;
}

// ---------------------------------------------------------------------------

// Independent reference for a perfect lattice: the textbook M4 spline
// (Monaghan 1992) summed over the lattice by hand, h/dx solved by Newton.
struct LatticeReference {
  double h_over_dx, rho_over_rho0, omega;
};

template <int D>
LatticeReference lattice_reference() {
  const double sigma = D == 1 ? 2.0 / 3.0 : (D == 2 ? 10.0 / (7.0 * kPi) : 1.0 / kPi);
  auto w = [](double q) {
    return q < 1.0 ? 1.0 - 1.5 * q * q + 0.75 * q * q * q
                   : (q < 2.0 ? 0.25 * (2.0 - q) * (2.0 - q) * (2.0 - q) : 0.0);
  };
  auto dw = [](double q) {
    return q < 1.0 ? -3.0 * q + 2.25 * q * q : (q < 2.0 ? -0.75 * (2.0 - q) * (2.0 - q) : 0.0);
  };
  std::vector<double> distances;  // lattice points within 4 dx, in units of dx
  const int reach = 4;
  std::array<int, 3> c{};
  for (c[0] = -reach; c[0] <= reach; ++c[0])
    for (c[1] = (D > 1 ? -reach : 0); c[1] <= (D > 1 ? reach : 0); ++c[1])
      for (c[2] = (D > 2 ? -reach : 0); c[2] <= (D > 2 ? reach : 0); ++c[2])
        distances.push_back(std::sqrt(double(c[0] * c[0] + c[1] * c[1] + c[2] * c[2])));
  // rho h^D / m = sigma Σ w(r/h) must equal eta^D.
  double s = kEta, sum = 0.0, dsum = 0.0;
  for (int it = 0; it < 50; ++it) {
    sum = dsum = 0.0;
    for (double r : distances) {
      sum += w(r / s);
      dsum += dw(r / s) * (-r / (s * s));
    }
    s -= (sigma * sum - std::pow(kEta, D)) / (sigma * dsum);
  }
  const double rho = sigma * sum / std::pow(s, D);  // in units of m / dx^D
  const double drho_dh = -D * rho / s + sigma / std::pow(s, D) * dsum;
  return {s, rho, 1.0 + s / (D * rho) * drho_dh};
}

template <int D>
void check_uniform_lattice(int per_axis, double rho_tolerance, double omega_tolerance) {
  Domain<D> domain;
  domain.upper = Vec<D>::Constant(2.0);  // rho0 = 3 over a box of side 2
  Particles<D> p = uniform_lattice<D>(domain, per_axis, 3.0);
  const Kernel kernel = cubic<D>();
  DensitySettings settings;
  settings.eta = kEta;
  CellList<D> cells;
  sph::compute_density(p, domain, kernel, settings, cells);
  const Deviation d = deviation_from(p, 3.0);
  testing::Test::RecordProperty("rho_deviation", std::to_string(d.rho));
  testing::Test::RecordProperty("omega_deviation", std::to_string(d.omega));
  EXPECT_LT(d.rho, rho_tolerance);
  EXPECT_LT(d.omega, omega_tolerance);
  expect_consistent(p, cells, kernel, settings, 2.0 * settings.tolerance);
  // Every particle of a perfect lattice sees the same neighbourhood, the one
  // summed by hand.
  const LatticeReference expected = lattice_reference<D>();
  const double dx = 2.0 / per_axis;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    ASSERT_NEAR(p.smoothing_length[i] / dx, expected.h_over_dx, 2e-6) << "particle " << i;
    ASSERT_NEAR(p.density[i] / 3.0, expected.rho_over_rho0, 4e-6) << "particle " << i;
    ASSERT_NEAR(p.omega[i], expected.omega, 1e-5) << "particle " << i;
  }
}

// Observed |rho/rho0 - 1|: 1.8e-3 (1D), 2.4e-4 (2D), 8.3e-4 (3D); observed
// |Omega - 1|: 2.0e-2, 8.9e-3, 1.9e-2. Both are the lattice sum of the cubic
// spline at h = 1.2 dx (reproduced by hand above), which no solver can
// improve; in 1D, (2/3)(1 + 2 w(1/1.2) + 2 w(2/1.2)) / 1.2 = 1.0018, so 1D
// is checked to 2e-3.
TEST(DensityLattice, Uniform1D) {
  check_uniform_lattice<1>(64, 2e-3, 2.5e-2);
}
TEST(DensityLattice, Uniform2D) {
  check_uniform_lattice<2>(24, 1e-3, 2.5e-2);
}
TEST(DensityLattice, Uniform3D) {
  check_uniform_lattice<3>(12, 1e-3, 2.5e-2);
}

// ---------------------------------------------------------------------------
// A jump of 8 in density across x = 1 (and across x = 0 = 2 by periodicity):
// equal masses, the lattice spacing doubling in 3D.

TEST(DensityJump, EightAcrossPlane3D) {
  Domain<3> domain;
  domain.upper = Vec<3>(2.0, 0.5, 0.5);
  const VecArray<3> dense = sph::regular_lattice<3>(Vec<3>(0.0, 0.0, 0.0), Vec<3>(1.0, 0.5, 0.5),
                                                    Eigen::Vector3i(32, 16, 16));
  const VecArray<3> sparse = sph::regular_lattice<3>(Vec<3>(1.0, 0.0, 0.0), Vec<3>(2.0, 0.5, 0.5),
                                                     Eigen::Vector3i(16, 8, 8));
  VecArray<3> x(3, dense.cols() + sparse.cols());
  x << dense, sparse;
  const double rho_dense = 8.0, rho_sparse = 1.0;
  Particles<3> p = make_particles<3>(x, rho_dense / (32.0 * 32.0 * 32.0));
  const Kernel kernel = cubic<3>();
  DensitySettings settings;
  CellList<3> cells;
  sph::compute_density(p, domain, kernel, settings, cells);
  expect_consistent(p, cells, kernel, settings, 2.0 * settings.tolerance);

  // Two supports of each side's own h: dense 2 H 1.2/32 = 0.15, sparse 0.3.
  double worst_dense = 0.0, worst_sparse = 0.0;
  int dense_count = 0, sparse_count = 0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const double xi = p.position(0, i);
    if (xi > 0.15 && xi < 0.85) {
      worst_dense = std::max(worst_dense, std::abs(p.density[i] / rho_dense - 1.0));
      ++dense_count;
    } else if (xi > 1.3 && xi < 1.7) {
      worst_sparse = std::max(worst_sparse, std::abs(p.density[i] / rho_sparse - 1.0));
      ++sparse_count;
    }
  }
  EXPECT_GT(dense_count, 4000);
  EXPECT_GT(sparse_count, 300);
  RecordProperty("dense_deviation", std::to_string(worst_dense));
  RecordProperty("sparse_deviation", std::to_string(worst_sparse));
  EXPECT_LT(worst_dense, 1e-3);
  EXPECT_LT(worst_sparse, 1e-3);
}

TEST(DensityJump, EightAcrossPlane1D) {
  // Spacing ratio 8 in 1D. The tolerance is the 1D lattice error (1.8e-3, see
  // DensityLattice.Uniform1D), so the check is against the uniform-lattice
  // value rho0 (1 + e) to 1e-3 relative.
  Domain<1> domain;
  domain.upper[0] = 2.0;
  using Count = Eigen::Matrix<int, 1, 1>;
  const VecArray<1> dense = sph::regular_lattice<1>(Vec<1>(0.0), Vec<1>(1.0), Count(256));
  const VecArray<1> sparse = sph::regular_lattice<1>(Vec<1>(1.0), Vec<1>(2.0), Count(32));
  VecArray<1> x(1, dense.cols() + sparse.cols());
  x << dense, sparse;
  Particles<1> p = make_particles<1>(x, 8.0 / 256.0);
  const Kernel kernel = cubic<1>();
  DensitySettings settings;
  CellList<1> cells;
  sph::compute_density(p, domain, kernel, settings, cells);
  expect_consistent(p, cells, kernel, settings, 2.0 * settings.tolerance);

  Particles<1> reference = uniform_lattice<1>(Domain<1>{}, 64, 1.0);
  CellList<1> reference_cells;
  sph::compute_density(reference, Domain<1>{}, kernel, settings, reference_cells);
  const double lattice_factor = reference.density[0];
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const double xi = p.position(0, i);
    // Two supports: dense 2 H 1.2/256 < 0.02, sparse 2 H 1.2/32 = 0.15.
    if (xi > 0.02 && xi < 0.98) {
      EXPECT_NEAR(p.density[i] / (8.0 * lattice_factor), 1.0, 1e-3) << "x = " << xi;
    } else if (xi > 1.15 && xi < 1.85) {
      EXPECT_NEAR(p.density[i] / lattice_factor, 1.0, 1e-3) << "x = " << xi;
    }
  }
}

// ---------------------------------------------------------------------------
// rho(x) = rho0 (1 + g x) on an open 1D box, by stretching a lattice so that
// equal masses sit at equal steps of the mass coordinate
//   M(x) = rho0 (x + g x² / 2),  x_i = (sqrt(1 + 2 g M_i / rho0) - 1) / g.
// The kernel convolution of a linear profile is exact, so what is left is the
// lattice quadrature error: the constant 1D lattice factor (measured on a
// uniform lattice and divided out) plus a part that the gradient brings in at
// second order in h.

double gradient_error(int n) {
  const double rho0 = 1.0, g = 1.0;
  Domain<1> domain;
  domain.boundary[0] = Boundary::open;
  const double total_mass = rho0 * (1.0 + 0.5 * g);
  const double m = total_mass / n;
  VecArray<1> x(1, n);
  for (int i = 0; i < n; ++i) x(0, i) = (std::sqrt(1.0 + 2.0 * g * (i + 0.5) * m / rho0) - 1.0) / g;
  Particles<1> p = make_particles<1>(x, m);
  const Kernel kernel = cubic<1>();
  DensitySettings settings;
  settings.tolerance = 1e-12;  // far below the error measured
  CellList<1> cells;
  sph::compute_density(p, domain, kernel, settings, cells);

  Particles<1> lattice = uniform_lattice<1>(Domain<1>{}, 64, 1.0);
  CellList<1> lattice_cells;
  sph::compute_density(lattice, Domain<1>{}, kernel, settings, lattice_cells);
  const double lattice_factor = lattice.density[0];

  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    const double xi = p.position(0, i);
    if (xi < 0.25 || xi > 0.75) continue;  // far from the open ends at every resolution
    const double exact = rho0 * (1.0 + g * xi) * lattice_factor;
    worst = std::max(worst, std::abs(p.density[i] / exact - 1.0));
  }
  return worst;
}

TEST(DensityGradient, LinearProfileSecondOrderInH) {
  const double e1 = gradient_error(100), e2 = gradient_error(200), e3 = gradient_error(400);
  const double order12 = std::log2(e1 / e2), order23 = std::log2(e2 / e3);
  std::ostringstream errors;
  errors << e1 << ' ' << e2 << ' ' << e3;
  RecordProperty("max_relative_errors", errors.str());
  EXPECT_GT(order12, 1.7) << "errors " << e1 << ", " << e2;
  EXPECT_GT(order23, 1.7) << "errors " << e2 << ", " << e3;
  EXPECT_LT(e1, 1e-3);
}

// ---------------------------------------------------------------------------
// Start guesses. The reference is a good guess, eta (m / rho0)^(1/D).

template <int D>
Particles<D> jittered_lattice(const Domain<D>& domain, int per_axis, long seed) {
  Particles<D> p = uniform_lattice<D>(domain, per_axis, 1.0);
  const double spacing = (domain.upper[0] - domain.lower[0]) / per_axis;
  sph::jitter_positions(p, domain, 0.25, spacing, seed);
  return p;
}

template <int D>
void expect_same_solution(const Particles<D>& a, const Particles<D>& b, double tolerance) {
  double worst_h = 0.0, worst_rho = 0.0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    worst_h = std::max(worst_h, std::abs(a.smoothing_length[i] / b.smoothing_length[i] - 1.0));
    worst_rho = std::max(worst_rho, std::abs(a.density[i] / b.density[i] - 1.0));
  }
  EXPECT_LT(worst_h, tolerance);
  EXPECT_LT(worst_rho, D * tolerance);  // rho ∝ h^-D
}

template <int D>
void check_start_guesses(int per_axis, Boundary second_axis) {
  Domain<D> domain;
  if (D > 1) domain.boundary[1] = second_axis;
  const Kernel kernel = cubic<D>();
  DensitySettings settings;
  const Particles<D> initial = jittered_lattice<D>(domain, per_axis, 5);
  const double good = kEta / per_axis;  // rho0 = 1 on the unit box

  Particles<D> reference = initial;
  reference.smoothing_length.setConstant(good);
  CellList<D> cells;
  const DensityStatistics good_stats =
      sph::compute_density(reference, domain, kernel, settings, cells);
  expect_consistent(reference, cells, kernel, settings, 2.0 * settings.tolerance);

  for (double factor : {0.1, 10.0}) {
    SCOPED_TRACE("start guess " + std::to_string(factor) + " x good");
    Particles<D> p = initial;
    // Alternate bad guesses, so neighbours start from guesses off both ways.
    for (Eigen::Index i = 0; i < p.size(); ++i)
      p.smoothing_length[i] = good * (i % 2 ? factor : 1.0 / factor);
    CellList<D> bad_cells;
    const DensityStatistics stats = sph::compute_density(p, domain, kernel, settings, bad_cells);
    expect_consistent(p, bad_cells, kernel, settings, 2.0 * settings.tolerance);
    // Both solutions are within the h tolerance of the root.
    expect_same_solution(p, reference, 4.0 * settings.tolerance);
    EXPECT_GT(stats.iterations, good_stats.iterations);
  }
}

// A guess is clamped below the largest h the box allows (H h = half a
// periodic side): 10× too large fits in 1D and 2D; the 3D box of 12³ caps it
// at 2.5×, a box large enough for 10× (48³) costs 100× more.
TEST(DensityStartGuess, TenTimesOffBothWays1D) {
  check_start_guesses<1>(200, Boundary::open);
}
TEST(DensityStartGuess, TenTimesOffBothWays2D) {
  check_start_guesses<2>(48, Boundary::open);
}
TEST(DensityStartGuess, TenTimesOffBothWays3D) {
  check_start_guesses<3>(12, Boundary::periodic);
}

TEST(DensityStartGuess, RootJustBelowTheBoxLimit) {
  // Twelve particles on a periodic line; the one at 0.5262 is far from the
  // rest and its root, h = 0.24955, lies just below the limit the box allows
  // (H h <= 1/2, so h <= 0.25). From small guesses its iterates grow while it
  // sees nobody, and a step then lands past the limit: that once gave a false
  // "too few neighbours" error; the limit itself must be tried first.
  const std::vector<double> xs = {0.2018, 0.2109, 0.3201, 0.5262, 0.8161, 0.8795,
                                  0.9337, 0.9649, 0.9824, 0.9944, 0.0071, 0.0104};
  VecArray<1> x(1, static_cast<Eigen::Index>(xs.size()));
  for (std::size_t i = 0; i < xs.size(); ++i) x(0, static_cast<Eigen::Index>(i)) = xs[i];
  const Domain<1> domain;
  const Kernel kernel = cubic<1>();
  Particles<1> reference = make_particles<1>(x, 1.0 / 12.0);
  reference.smoothing_length.setConstant(0.1);
  CellList<1> cells;
  sph::compute_density(reference, domain, kernel, DensitySettings{}, cells);
  EXPECT_NEAR(reference.smoothing_length[3], 0.24955, 1e-5);
  for (double guess : {0.001, 0.005, 0.01, 0.02, 0.05}) {
    Particles<1> p = make_particles<1>(x, 1.0 / 12.0);
    p.smoothing_length.setConstant(guess);
    ASSERT_NO_THROW(sph::compute_density(p, domain, kernel, DensitySettings{}, cells))
        << "guess " << guess;
    expect_same_solution(p, reference, 4e-6);
  }
}

TEST(DensityStartGuess, ZeroGuessMeansSpacing) {
  Domain<2> domain;
  Particles<2> p = jittered_lattice<2>(domain, 20, 8);  // smoothing_length is zero
  const Kernel kernel = cubic<2>();
  DensitySettings settings;
  CellList<2> cells;
  sph::compute_density(p, domain, kernel, settings, cells);
  expect_consistent(p, cells, kernel, settings, 2.0 * settings.tolerance);
}

TEST(DensityStartGuess, HOutgrowingTheCellsMissesNoNeighbour) {
  // Guesses 10× too small and a cell list built for them: h grows to ten
  // times the cell size, and the result must equal the one from good guesses
  // with every neighbour found (compute_density searches as many cells as
  // each particle's radius needs; the lists it leaves must be complete).
  Domain<3> domain;
  domain.boundary[1] = Boundary::open;
  const Kernel kernel = cubic<3>();
  DensitySettings settings;
  const Particles<3> initial = jittered_lattice<3>(domain, 12, 3);
  const double good = kEta / 12.0;

  Particles<3> reference = initial;
  reference.smoothing_length.setConstant(good);
  CellList<3> reference_cells;
  sph::compute_density(reference, domain, kernel, settings, reference_cells);

  Particles<3> p = initial;
  p.smoothing_length.setConstant(0.1 * good);
  CellList<3> cells;
  cells.build(p.position, domain, kernel.support() * 0.1 * good);
  ASSERT_LT(cells.max_radius(), kernel.support() * good);
  sph::NeighbourList gathered;
  sph::compute_density(p, domain, kernel, settings, cells, &gathered);
  expect_consistent(p, cells, kernel, settings, 2.0 * settings.tolerance);
  expect_same_solution(p, reference, 4.0 * settings.tolerance);
  expect_lists_complete(p, domain, kernel, cells, gathered);
}

// ---------------------------------------------------------------------------
// The sums at the returned h against all pairs, on random (not lattice)
// positions in a half-open box, from guesses that make h outgrow the cells.

TEST(DensityBruteForce, SumsEqualAllPairsAtReturnedH) {
  Domain<2> domain;
  domain.boundary = {Boundary::open, Boundary::periodic};
  const Eigen::Index n = 900;
  std::srand(1);
  VecArray<2> x = (VecArray<2>::Random(2, n).array() + 1.0) * 0.5;  // uniform in [0, 1]²
  for (Eigen::Index i = 0; i < n; ++i) x(1, i) = std::min(x(1, i), 0.999999);
  Particles<2> p = make_particles<2>(x, 1.0 / n);
  // Good h is about 1.2 / 30 = 0.04: every guess is too small, so h outgrows the cells.
  for (Eigen::Index i = 0; i < n; ++i) p.smoothing_length[i] = (i % 3 ? 0.003 : 0.01);
  const Kernel kernel = cubic<2>();
  DensitySettings settings;
  CellList<2> cells;
  sph::NeighbourList gathered;
  sph::compute_density(p, domain, kernel, settings, cells, &gathered);
  expect_consistent(p, cells, kernel, settings, 2.0 * settings.tolerance);
  expect_lists_complete(p, domain, kernel, cells, gathered);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double h = p.smoothing_length[i];
    double rho = 0.0, drho_dh = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) {
      const double r = domain.separation(x.col(i), x.col(j)).norm();
      rho += p.mass[j] * kernel.W(r, h);
      drho_dh += p.mass[j] * kernel.dW_dh(r, h);
    }
    ASSERT_NEAR(p.density[i] / rho, 1.0, 1e-12) << "particle " << i;
    ASSERT_NEAR(p.omega[i], 1.0 + h / (2.0 * rho) * drho_dh, 1e-10) << "particle " << i;
  }
}

TEST(DensityBruteForce, NoParticles) {
  Particles<3> p(0);
  CellList<3> cells;
  const DensityStatistics stats =
      sph::compute_density(p, Domain<3>{}, cubic<3>(), DensitySettings{}, cells);
  EXPECT_EQ(stats.iterations, 0);
  EXPECT_EQ(stats.kernel_evaluations, 0);
}

// ---------------------------------------------------------------------------

// The bracket [lo, hi] printed in a message.
std::pair<double, double> bracket_in(const std::string& message) {
  const std::regex pattern(R"(bracket \[([^,\]]+), ([^\]]+)\])");
  std::smatch match;
  if (!std::regex_search(message, match, pattern)) return {NAN, NAN};
  return {std::stod(match[1]), std::stod(match[2])};
}

TEST(DensityErrors, NonConvergenceNamesParticleAndBracket) {
  Domain<1> domain;
  const Kernel kernel = cubic<1>();
  const Particles<1> initial = uniform_lattice<1>(domain, 50, 1.0);
  Particles<1> converged = initial;
  CellList<1> cells;
  sph::compute_density(converged, domain, kernel, DensitySettings{}, cells);
  const double h_root = converged.smoothing_length[0];

  for (int iterations : {1, 2}) {
    Particles<1> p = initial;
    p.smoothing_length.setConstant(10.0 * kEta / 50.0);
    DensitySettings settings;
    settings.max_iterations = iterations;
    try {
      sph::compute_density(p, domain, kernel, settings, cells);
      FAIL() << "expected a DensityError with max_iterations = " << iterations;
    } catch (const DensityError& error) {
      const std::string message = error.what();
      SCOPED_TRACE(message);
      EXPECT_NE(message.find("particle 1000 (index 0)"), std::string::npos);
      EXPECT_NE(message.find("did not converge in " + std::to_string(iterations)),
                std::string::npos);
      const auto [lo, hi] = bracket_in(message);
      EXPECT_LE(lo, h_root);  // the interval printed holds the root
      EXPECT_GE(hi, h_root);
    }
  }
}

TEST(DensityErrors, IsolatedParticleInOpenBox) {
  // A 2×2×2 cluster in one corner and one particle in the opposite corner.
  // Within the largest h the open box allows (H h = 4 box sides) the lone
  // particle reaches the cluster, but eight neighbours that far give too
  // little mass: sigma (1 + 8 w(q >= 0.78)) < eta³. It must fail by name,
  // not loop.
  Domain<3> domain;
  domain.boundary = {Boundary::open, Boundary::open, Boundary::open};
  VecArray<3> x(3, 9);
  int k = 0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < 2; ++c) x.col(k++) = Vec<3>(0.05 * a, 0.05 * b, 0.05 * c);
  x.col(8) = Vec<3>(0.95, 0.95, 0.95);
  Particles<3> p = make_particles<3>(x, 1.0);
  p.id[8] = 77;
  CellList<3> cells;
  try {
    sph::compute_density(p, domain, cubic<3>(), DensitySettings{}, cells);
    FAIL() << "expected a DensityError for the isolated particle";
  } catch (const DensityError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("particle 77 (index 8)"), std::string::npos) << message;
    EXPECT_NE(message.find("isolated"), std::string::npos) << message;
  }
}

TEST(DensityErrors, LoneParticleInPeriodicBox) {
  // Its own images are not neighbours (minimum image): no root either.
  Particles<2> p = make_particles<2>(VecArray<2>::Constant(2, 1, 0.5), 1.0);
  CellList<2> cells;
  EXPECT_THROW(sph::compute_density(p, Domain<2>{}, cubic<2>(), DensitySettings{}, cells),
               DensityError);
}

// ---------------------------------------------------------------------------

TEST(DensityThreads, OneAndTwoThreadsBitwiseIdentical) {
  Domain<3> domain;
  domain.boundary[2] = Boundary::open;
  const Particles<3> initial = jittered_lattice<3>(domain, 14, 21);
  const Kernel kernel = cubic<3>();
  DensitySettings settings;
  const int threads = omp_get_max_threads();
  Particles<3> one = initial, two = initial;
  // Bad guesses, so that both runs search far and bisect.
  const double good = kEta / 14.0;
  for (Eigen::Index i = 0; i < initial.size(); ++i)
    one.smoothing_length[i] = two.smoothing_length[i] = good * (i % 2 ? 0.1 : 3.0);
  CellList<3> cells_one, cells_two;
  sph::NeighbourList gathered_one, gathered_two;
  omp_set_num_threads(1);
  const DensityStatistics s1 =
      sph::compute_density(one, domain, kernel, settings, cells_one, &gathered_one);
  omp_set_num_threads(2);
  const DensityStatistics s2 =
      sph::compute_density(two, domain, kernel, settings, cells_two, &gathered_two);
  omp_set_num_threads(threads);
  EXPECT_EQ(gathered_one.offset, gathered_two.offset);
  EXPECT_EQ(gathered_one.index, gathered_two.index);
  const auto bytes = static_cast<std::size_t>(initial.size()) * sizeof(double);
  EXPECT_EQ(std::memcmp(one.smoothing_length.data(), two.smoothing_length.data(), bytes), 0);
  EXPECT_EQ(std::memcmp(one.density.data(), two.density.data(), bytes), 0);
  EXPECT_EQ(std::memcmp(one.omega.data(), two.omega.data(), bytes), 0);
  EXPECT_EQ(s1.iterations, s2.iterations);
  EXPECT_EQ(s1.kernel_evaluations, s2.kernel_evaluations);
}

// ---------------------------------------------------------------------------
// Kept lists. A smooth flow (every particle drifts a tenth of a spacing a
// pass, with a shear of up to a fiftieth more) and one particle jumping 0.6
// spacings a pass, more than the skin (0.15 of the gather radius, about 0.4
// spacings): the guard has to refuse the lists around it, or they would miss
// the neighbours the jump brings and h and rho would differ. The lattices
// are large enough that the jumper's surroundings are under a fifth of the
// particles (more would start a new epoch every other pass).

template <int D>
void check_kept_lists_match_search() {
  Domain<D> domain;
  constexpr int kPerAxis = D == 1 ? 256 : (D == 2 ? 40 : 20);
  const double spacing = 1.0 / kPerAxis;
  Particles<D> with = jittered_lattice<D>(domain, kPerAxis, 5);
  Particles<D> without = with;
  const Kernel kernel = cubic<D>();
  DensitySettings kept;
  kept.list_skin = 0.15;
  const DensitySettings none;
  CellList<D> cells_with, cells_without;
  sph::NeighbourList gathered_with, gathered_without;
  sph::GatherCache<D> cache;
  const auto bytes = static_cast<std::size_t>(with.size()) * sizeof(double);
  for (int pass = 0; pass < 12; ++pass) {
    SCOPED_TRACE("pass " + std::to_string(pass));
    sph::compute_density(with, domain, kernel, kept, cells_with, &gathered_with, nullptr, &cache);
    sph::compute_density(without, domain, kernel, none, cells_without, &gathered_without);
    ASSERT_EQ(std::memcmp(with.smoothing_length.data(), without.smoothing_length.data(), bytes), 0);
    ASSERT_EQ(std::memcmp(with.density.data(), without.density.data(), bytes), 0);
    ASSERT_EQ(std::memcmp(with.omega.data(), without.omega.data(), bytes), 0);
    ASSERT_EQ(gathered_with.index, gathered_without.index);
    ASSERT_EQ(gathered_with.distance, gathered_without.distance);
    for (Eigen::Index i = 0; i < with.size(); ++i) {
      Vec<D> step = Vec<D>::Constant(0.1 * spacing);
      if constexpr (D > 1) step[0] += 0.02 * spacing * std::sin(2.0 * kPi * with.position(1, i));
      if (i == with.size() / 2) step[0] += 0.6 * spacing;
      with.position.col(i) += step;
      domain.wrap(with.position.col(i));
      without.position.col(i) = with.position.col(i);
    }
  }
  // The lists were used, and the guard refused some: most passes reuse
  // them, and every pass after the first has particles that searched.
  EXPECT_GT(cache.reused, 6 * with.size());
  EXPECT_GE(cache.searched, 11);
}

TEST(DensityKeptLists, SameAsSearchingEveryPass1D) {
  check_kept_lists_match_search<1>();
}
TEST(DensityKeptLists, SameAsSearchingEveryPass2D) {
  check_kept_lists_match_search<2>();
}
TEST(DensityKeptLists, SameAsSearchingEveryPass3D) {
  check_kept_lists_match_search<3>();
}

}  // namespace
