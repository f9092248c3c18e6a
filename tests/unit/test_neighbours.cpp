// Unit tests of the neighbour search (include/sph/neighbours.hpp): the cell
// list and the symmetric CSR list must find exactly the pairs the O(N²)
// reference finds (SWIFT's test27cells rule), compared as sorted index sets.
//
//   NeighbourBruteForce.*/D3_random_varying_POP  random or lattice positions,
//       uniform h or h varying 100× along x, every periodic/open pattern;
//       gather radius H h_i through for_each_candidate, and the symmetric
//       radius H max(h_i, h_j) through build_symmetric_neighbours and
//       symmetric_from_gathered; cells of H max h (3^D cells suffice) and of
//       H min h (the radius search spans several cells).
//   NeighbourFewCells.*   periodic axes with one and two cells.
//   NeighbourEdges.*      particles exactly on cell faces and box edges.
//   NeighbourEmpty.*      N = 0 and N = 1, and the half-box limit.
//   NeighbourThreads.*    the symmetric list is the same for 1 and 2 threads.

#include <gtest/gtest.h>
#include <omp.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "../support/reference_neighbours.hpp"
#include "sph/domain.hpp"
#include "sph/neighbours.hpp"
#include "sph/particles.hpp"
#include "sph/problems.hpp"

namespace {

using sph::Boundary;
using sph::CellList;
using sph::Domain;
using sph::NeighbourList;
using sph::ScalarArray;
using sph::Vec;
using sph::VecArray;

constexpr double kSupport = 2.0;  // H of the cubic spline; the search does not care

using IndexSets = std::vector<std::vector<std::int32_t>>;

IndexSets sorted_sets(const NeighbourList& list, Eigen::Index n) {
  EXPECT_EQ(static_cast<Eigen::Index>(list.offset.size()), n + 1);
  EXPECT_EQ(list.total(), static_cast<std::int64_t>(list.index.size()));
  IndexSets sets(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    sets[i].assign(list.index.begin() + list.offset[i], list.index.begin() + list.offset[i + 1]);
    std::sort(sets[i].begin(), sets[i].end());
  }
  return sets;
}

// Gather sets through the cell list: candidates filtered with the reference's
// own criterion, so that only the candidate set is under test. `radius_query`
// picks for_each_candidate(x, H h_i, visit), which searches as many cells as
// the radius needs, over the 3^D-cell for_each_candidate(x, visit). Also
// checks that no candidate is visited twice.
template <int D>
IndexSets gather_sets(const CellList<D>& cells, const VecArray<D>& x, const ScalarArray& h,
                      const Domain<D>& domain, bool radius_query) {
  IndexSets sets(x.cols());
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    std::vector<std::int32_t> candidates;
    auto visit = [&](std::int32_t j) {
      candidates.push_back(j);
      if (j == i) return;
      const double r2 = domain.separation(x.col(i), x.col(j)).squaredNorm();
      if (r2 < kSupport * kSupport * h[i] * h[i]) sets[i].push_back(j);
    };
    if (radius_query) {
      cells.for_each_candidate(x.col(i), kSupport * h[i], visit);
    } else {
      cells.for_each_candidate(x.col(i), visit);
    }
    std::sort(candidates.begin(), candidates.end());
    EXPECT_TRUE(std::adjacent_find(candidates.begin(), candidates.end()) == candidates.end())
        << "particle " << i << " visited a candidate twice";
    std::sort(sets[i].begin(), sets[i].end());
  }
  return sets;
}

bool each_list_sorted(const NeighbourList& list) {
  for (std::size_t i = 0; i + 1 < list.offset.size(); ++i)
    if (!std::is_sorted(list.index.begin() + list.offset[i],
                        list.index.begin() + list.offset[i + 1]))
      return false;
  return true;
}

// Compares every search with the reference, as sorted sets per particle:
//   the 3^D-cell gather (only when the cells allow it: max_radius >= H max h),
//   the radius gather, build_symmetric_neighbours, and symmetric_from_gathered
//   applied to the reference gather lists.
// Once per cell size in `min_cell_sizes`; 0 stands for the 3^D requirement,
// H max h; a smaller size exercises the radius search over more cells.
template <int D>
void expect_matches_brute_force(const VecArray<D>& x, const ScalarArray& h, const Domain<D>& domain,
                                std::vector<double> min_cell_sizes) {
  const Eigen::Index n = x.cols();
  const double max_h = n ? h.maxCoeff() : 0.0;
  const NeighbourList brute_gather = sph::brute_force_neighbours(x, h, kSupport, domain, false);
  const IndexSets expected_gather = sorted_sets(brute_gather, n);
  const IndexSets expected_symmetric =
      sorted_sets(sph::brute_force_neighbours(x, h, kSupport, domain, true), n);
  NeighbourList from_gathered;
  sph::symmetric_from_gathered(brute_gather, from_gathered);
  EXPECT_EQ(sorted_sets(from_gathered, n), expected_symmetric) << "symmetric_from_gathered";
  {
    // The same gather lists with their distances and radii, as the density
    // pass gives them: only the entries beyond a row's own radius move, and
    // the result is the transpose's, entry for entry.
    NeighbourList with_distances;
    with_distances.radius.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      with_distances.radius[i] = kSupport * h[i];
      for (Eigen::Index j = 0; j < n; ++j) {
        const double r = domain.separation(x.col(i), x.col(j)).norm();
        if (j != i && r < with_distances.radius[i]) {
          with_distances.index.push_back(static_cast<std::int32_t>(j));
          with_distances.distance.push_back(r);
        }
      }
      with_distances.offset.push_back(static_cast<std::int64_t>(with_distances.index.size()));
    }
    NeighbourList without = with_distances, by_transpose, by_distance;
    without.distance.clear();
    without.radius.clear();
    sph::symmetric_from_gathered(without, by_transpose);
    sph::symmetric_from_gathered(with_distances, by_distance);
    EXPECT_EQ(sorted_sets(by_transpose, n), expected_symmetric) << "symmetric_from_gathered";
    EXPECT_EQ(by_distance.offset, by_transpose.offset) << "symmetric_from_gathered, distances";
    EXPECT_EQ(by_distance.index, by_transpose.index) << "symmetric_from_gathered, distances";
  }
  {
    // Rows for some particles only, as individual time steps ask for them:
    // every third particle, found by the search alone and from those
    // particles' gather rows (the density pass's), each row the whole
    // symmetric set of its particle.
    std::vector<std::int32_t> active;
    NeighbourList gather_rows;
    for (Eigen::Index i = 0; i < n; i += 3) {
      active.push_back(static_cast<std::int32_t>(i));
      gather_rows.index.insert(gather_rows.index.end(),
                               brute_gather.index.begin() + brute_gather.offset[i],
                               brute_gather.index.begin() + brute_gather.offset[i + 1]);
      gather_rows.offset.push_back(static_cast<std::int64_t>(gather_rows.index.size()));
    }
    for (const NeighbourList* given : std::array<const NeighbourList*, 2>{nullptr, &gather_rows}) {
      SCOPED_TRACE(given ? "from the gather rows" : "searched");
      NeighbourList rows;
      sph::active_symmetric_neighbours<D>(x, h, kSupport, domain, active, given, rows);
      ASSERT_EQ(rows.offset.size(), active.size() + 1);
      for (std::size_t k = 0; k < active.size(); ++k) {
        const std::vector<std::int32_t> row(rows.index.begin() + rows.offset[k],
                                            rows.index.begin() + rows.offset[k + 1]);
        EXPECT_EQ(row, expected_symmetric[active[k]]) << "row of particle " << active[k];
      }
    }
  }
  std::int64_t pairs = 0;
  for (const IndexSets::value_type& set : expected_symmetric)
    pairs += static_cast<std::int64_t>(set.size());
  EXPECT_EQ(pairs % 2, 0);  // the symmetric criterion is symmetric: every pair twice

  for (double min_cell_size : min_cell_sizes) {
    SCOPED_TRACE("min cell size " + std::to_string(min_cell_size));
    const bool three_cells = min_cell_size <= 0.0 || min_cell_size >= kSupport * max_h;
    if (min_cell_size <= 0.0) min_cell_size = kSupport * max_h;
    CellList<D> cells;
    cells.build(x, domain, min_cell_size);
    if (three_cells) {
      ASSERT_GE(cells.max_radius(), kSupport * max_h) << "cell list too fine for the test radius";
      const IndexSets got_gather = gather_sets(cells, x, h, domain, false);
      for (Eigen::Index i = 0; i < n; ++i)
        ASSERT_EQ(got_gather[i], expected_gather[i]) << "3^D gather, particle " << i;
    }
    const IndexSets got_radius_gather = gather_sets(cells, x, h, domain, true);
    NeighbourList list;
    sph::build_symmetric_neighbours(cells, x, h, kSupport, domain, list);
    EXPECT_TRUE(each_list_sorted(list));
    const IndexSets got_symmetric = sorted_sets(list, n);
    for (Eigen::Index i = 0; i < n; ++i) {
      ASSERT_EQ(got_radius_gather[i], expected_gather[i]) << "radius gather, particle " << i;
      ASSERT_EQ(got_symmetric[i], expected_symmetric[i]) << "symmetric set of particle " << i;
    }
  }
}

template <int D>
void expect_matches_brute_force(const VecArray<D>& x, const ScalarArray& h, const Domain<D>& domain,
                                double min_cell_size = 0.0) {
  expect_matches_brute_force<D>(x, h, domain, std::vector<double>{min_cell_size});
}

// ---------------------------------------------------------------------------
// The grid of cases: dimension × layout × smoothing lengths × boundaries.

struct SearchCase {
  int dimension;
  bool lattice;            // else uniform random
  bool varying_h;          // else uniform h
  std::string boundaries;  // one letter per axis: P periodic, O open
};

template <int D>
Domain<D> make_domain(const std::string& boundaries) {
  // An offset, anisotropic box, so that neither lower = 0 nor equal sides is assumed.
  Domain<D> domain;
  for (int k = 0; k < D; ++k) {
    domain.lower[k] = -0.3 + 0.1 * k;
    domain.upper[k] = domain.lower[k] + 1.0 + 0.25 * k;
    domain.boundary[k] = boundaries[k] == 'P' ? Boundary::periodic : Boundary::open;
  }
  return domain;
}

template <int D>
void run_case(const SearchCase& c) {
  const Domain<D> domain = make_domain<D>(c.boundaries);
  const int per_axis = D == 1 ? 400 : (D == 2 ? 24 : 10);
  Eigen::Matrix<int, D, 1> counts = Eigen::Matrix<int, D, 1>::Constant(per_axis);
  Eigen::Index n = 1;
  for (int k = 0; k < D; ++k) n *= counts[k];
  VecArray<D> x;
  if (c.lattice) {
    x = sph::regular_lattice<D>(domain.lower, domain.upper, counts);
  } else {
    std::mt19937_64 random(17 + D);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    x.resize(D, n);
    for (Eigen::Index i = 0; i < n; ++i)
      for (int k = 0; k < D; ++k)
        x(k, i) = domain.lower[k] + unit(random) * (domain.upper[k] - domain.lower[k]);
  }
  const double spacing = std::pow(domain.size().prod() / static_cast<double>(n), 1.0 / D);
  ScalarArray h(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (c.varying_h) {
      // 100× from one side of the box to the other, largest 2 spacings.
      const double u = (x(0, i) - domain.lower[0]) / (domain.upper[0] - domain.lower[0]);
      h[i] = 2.0 * spacing * std::pow(0.01, u);
    } else {
      h[i] = 1.1 * spacing;
    }
  }
  // Cells of H max h (3^D cells suffice), and of H min h (the radius search
  // spans several cells).
  expect_matches_brute_force<D>(x, h, domain, {0.0, kSupport * h.minCoeff()});
}

class NeighbourBruteForce : public testing::TestWithParam<SearchCase> {};

TEST_P(NeighbourBruteForce, GatherAndSymmetricSetsMatch) {
  const SearchCase& c = GetParam();
  switch (c.dimension) {
    case 1:
      run_case<1>(c);
      break;
    case 2:
      run_case<2>(c);
      break;
    case 3:
      run_case<3>(c);
      break;
  }
}

std::vector<SearchCase> all_search_cases() {
  const std::vector<std::vector<std::string>> patterns = {
      {"P", "O"}, {"PP", "OO", "PO", "OP"}, {"PPP", "OOO", "POP", "OPO", "OOP"}};
  std::vector<SearchCase> cases;
  for (int d = 1; d <= 3; ++d)
    for (const std::string& b : patterns[d - 1])
      for (bool lattice : {false, true})
        for (bool varying : {false, true}) cases.push_back({d, lattice, varying, b});
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Neighbour, NeighbourBruteForce, testing::ValuesIn(all_search_cases()),
                         [](const testing::TestParamInfo<SearchCase>& info) {
                           const SearchCase& c = info.param;
                           return "D" + std::to_string(c.dimension) +
                                  (c.lattice ? "_lattice" : "_random") +
                                  (c.varying_h ? "_varying_" : "_uniform_") + c.boundaries;
                         });

// ---------------------------------------------------------------------------
// Periodic axes with one and two cells: the 3 offsets land on the same cell,
// and the reach is half the box, not one cell.

template <int D>
VecArray<D> random_positions(const Domain<D>& domain, Eigen::Index n, unsigned seed) {
  std::mt19937_64 random(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  VecArray<D> x(D, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (int k = 0; k < D; ++k)
      x(k, i) = domain.lower[k] + unit(random) * (domain.upper[k] - domain.lower[k]);
  return x;
}

TEST(NeighbourFewCells, OneCellPeriodic1D) {
  Domain<1> domain;  // [0, 1), periodic
  const VecArray<1> x = random_positions<1>(domain, 60, 3);
  CellList<1> cells;
  cells.build(x, domain, 0.6);
  ASSERT_EQ(cells.cells_per_axis()[0], 1);
  EXPECT_DOUBLE_EQ(cells.max_radius(), 0.5);
  // The largest radius the minimum image allows: H h = L / 2.
  ScalarArray h = ScalarArray::Constant(60, 0.25);
  expect_matches_brute_force<1>(x, h, domain, 0.6);
  for (Eigen::Index i = 0; i < 60; ++i) h[i] = 0.0025 + 0.2475 * i / 59.0;
  expect_matches_brute_force<1>(x, h, domain, 0.6);
}

TEST(NeighbourFewCells, TwoCellsPeriodic1D) {
  Domain<1> domain;
  const VecArray<1> x = random_positions<1>(domain, 60, 4);
  CellList<1> cells;
  cells.build(x, domain, 0.4);
  ASSERT_EQ(cells.cells_per_axis()[0], 2);
  EXPECT_DOUBLE_EQ(cells.max_radius(), 0.5);  // half the box, more than one cell (0.5)
  ScalarArray h = ScalarArray::Constant(60, 0.24);
  expect_matches_brute_force<1>(x, h, domain, 0.4);
}

TEST(NeighbourFewCells, OneAndTwoCellsPeriodic3D) {
  // Axes with 5, 1 and 2 cells: the reach is limited by the 1-cell axis to
  // half its length, 0.125.
  Domain<3> domain;
  domain.upper = Vec<3>(1.0, 0.25, 0.5);
  const VecArray<3> x = random_positions<3>(domain, 500, 5);
  CellList<3> cells;
  cells.build(x, domain, 0.2);
  ASSERT_EQ(cells.cells_per_axis()[0], 5);
  ASSERT_EQ(cells.cells_per_axis()[1], 1);
  ASSERT_EQ(cells.cells_per_axis()[2], 2);
  EXPECT_DOUBLE_EQ(cells.max_radius(), 0.125);
  ScalarArray h(500);
  for (Eigen::Index i = 0; i < 500; ++i) h[i] = 0.0625 * std::pow(0.01, x(0, i));
  expect_matches_brute_force<3>(x, h, domain, 0.2);
  h.setConstant(0.0625);
  expect_matches_brute_force<3>(x, h, domain, 0.2);
}

TEST(NeighbourFewCells, TwoCellsMixed2D) {
  // Periodic x with two cells, open y with two cells (open: unlimited reach).
  Domain<2> domain;
  domain.boundary[1] = Boundary::open;
  const VecArray<2> x = random_positions<2>(domain, 300, 6);
  CellList<2> cells;
  cells.build(x, domain, 0.45);
  ASSERT_EQ(cells.cells_per_axis()[0], 2);
  ASSERT_EQ(cells.cells_per_axis()[1], 2);
  EXPECT_DOUBLE_EQ(cells.max_radius(), 0.5);
  ScalarArray h = ScalarArray::Constant(300, 0.2);
  expect_matches_brute_force<2>(x, h, domain, 0.45);
}

TEST(NeighbourFewCells, MaxRadiusReportsWhatIsSafe) {
  // A request finer than the cap allows still reports a radius covering one cell.
  Domain<3> domain;
  const VecArray<3> x = random_positions<3>(domain, 8, 7);
  CellList<3> cells;
  cells.build(x, domain, 0.01);
  for (int k = 0; k < 3; ++k) EXPECT_LE(cells.cells_per_axis()[k], 3);
  EXPECT_GE(cells.max_radius(), 0.01);
  EXPECT_LE(cells.max_radius(), 0.5);
}

// ---------------------------------------------------------------------------
// Particles exactly on cell faces and box edges.

TEST(NeighbourEdges, DyadicLatticeOnCellFaces2D) {
  // Cells of exactly 1/8, lattice of 1/16 including x = 0 and x = 1 on the
  // open axis; the radius equals the cell width, so pairs exactly one width
  // apart are on the boundary of the criterion (excluded: r < H h).
  for (const char* pattern : {"OO", "PO", "OP", "PP"}) {
    Domain<2> domain;
    for (int k = 0; k < 2; ++k)
      domain.boundary[k] = pattern[k] == 'P' ? Boundary::periodic : Boundary::open;
    std::vector<Vec<2>> points;
    const int nx = domain.periodic(0) ? 16 : 17;  // periodic: x = 1 is x = 0
    const int ny = domain.periodic(1) ? 16 : 17;
    for (int a = 0; a < nx; ++a)
      for (int b = 0; b < ny; ++b) points.emplace_back(a / 16.0, b / 16.0);
    VecArray<2> x(2, static_cast<Eigen::Index>(points.size()));
    for (std::size_t i = 0; i < points.size(); ++i) x.col(static_cast<Eigen::Index>(i)) = points[i];
    const ScalarArray h = ScalarArray::Constant(x.cols(), 0.0625);  // H h = 1/8
    CellList<2> cells;
    cells.build(x, domain, 0.125);
    ASSERT_EQ(cells.cells_per_axis()[0], 8);
    ASSERT_EQ(cells.max_radius(), 0.125);
    SCOPED_TRACE(pattern);
    expect_matches_brute_force<2>(x, h, domain, 0.125);
    // The interior point (0.5, 0.5) has exactly its 8 lattice neighbours at
    // distances 1/16 and sqrt(2)/16; (2/16, 0) is at the radius and excluded.
    const IndexSets sets =
        sorted_sets(sph::brute_force_neighbours(x, h, kSupport, domain, true), x.cols());
    EXPECT_EQ(sets[8 * ny + 8].size(), 8u);
  }
}

TEST(NeighbourEdges, RandomPointsSnappedToFacesAndEdges3D) {
  // Coordinates drawn from the cell faces themselves (lower + c L / n, c = 0..n,
  // c = n only on open axes) and from the box edges, mixed with random ones.
  for (const char* pattern : {"OOO", "POP", "PPP", "OPO"}) {
    Domain<3> domain;
    domain.lower = Vec<3>(-0.37, 0.11, 2.0);
    domain.upper = Vec<3>(0.63, 1.41, 2.9);
    for (int k = 0; k < 3; ++k)
      domain.boundary[k] = pattern[k] == 'P' ? Boundary::periodic : Boundary::open;
    const double min_cell = 0.17;
    std::array<int, 3> faces{};
    for (int k = 0; k < 3; ++k)
      faces[k] = static_cast<int>(std::floor((domain.upper[k] - domain.lower[k]) / min_cell));
    std::mt19937_64 random(11);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const Eigen::Index n = 600;
    VecArray<3> x(3, n);
    for (Eigen::Index i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) {
        const double length = domain.upper[k] - domain.lower[k];
        const int top = domain.periodic(k) ? faces[k] - 1 : faces[k];
        const int c = std::uniform_int_distribution<int>(0, top)(random);
        const double choice = unit(random);
        if (choice < 0.6) {
          x(k, i) = domain.lower[k] + c * (length / faces[k]);
        } else if (choice < 0.7) {
          x(k, i) = domain.lower[k];
        } else if (choice < 0.8 && !domain.periodic(k)) {
          x(k, i) = domain.upper[k];
        } else {
          x(k, i) = domain.lower[k] + unit(random) * length;
        }
      }
    }
    ScalarArray h(n);
    for (Eigen::Index i = 0; i < n; ++i) h[i] = 0.5 * min_cell * std::pow(0.01, unit(random));
    h[0] = 0.5 * min_cell;  // the largest radius the cells allow
    CellList<3> cells;
    cells.build(x, domain, min_cell);
    ASSERT_EQ(cells.cells_per_axis()[0], faces[0]);
    SCOPED_TRACE(pattern);
    expect_matches_brute_force<3>(x, h, domain, min_cell);
  }
}

TEST(NeighbourEdges, OpenBoxEdges1D) {
  // Particles at x = lower and x = upper of an open axis, and on every face.
  Domain<1> domain;
  domain.lower[0] = -1.0;
  domain.upper[0] = 2.0;
  domain.boundary[0] = Boundary::open;
  VecArray<1> x(1, 31);
  for (int i = 0; i <= 30; ++i) x(0, i) = -1.0 + 0.1 * i;
  x(0, 30) = 2.0;  // exactly the upper edge
  const ScalarArray h = ScalarArray::Constant(31, 0.13);
  expect_matches_brute_force<1>(x, h, domain, 0.3);
  // Not periodic: the two ends are not neighbours.
  const IndexSets sets = sorted_sets(sph::brute_force_neighbours(x, h, kSupport, domain, true), 31);
  EXPECT_EQ(sets[0], (std::vector<std::int32_t>{1, 2}));
  EXPECT_EQ(sets[30], (std::vector<std::int32_t>{28, 29}));
}

// ---------------------------------------------------------------------------
// Degenerate sizes.

// The radius search skips rows of cells wholly beyond the radius and trims
// each row to the sphere's chord. Exact case: one particle at the centre of
// each cell, cells of side w, radius just under 2w (two cells' reach, a
// 5x5x5 block of 125 cells). Seen from a cell's centre, a row at offsets
// (2, 2) across the axis is (1.5w)² + (1.5w)² = 4.5w² > (2w)² away:
// skipped; every other row's chord still needs 5 cells. So 21 rows x 5 =
// 105 candidates, where the unpruned block has 125.
TEST(NeighbourPruning, RowsBeyondTheRadiusAreSkipped) {
  constexpr int kCells = 16;
  const double w = 1.0 / kCells;
  Domain<3> domain;
  for (int k = 0; k < 3; ++k) domain.boundary[k] = Boundary::periodic;
  VecArray<3> x(3, kCells * kCells * kCells);
  Eigen::Index n = 0;
  for (int a = 0; a < kCells; ++a)
    for (int b = 0; b < kCells; ++b)
      for (int c = 0; c < kCells; ++c)
        x.col(n++) = Vec<3>((a + 0.5) * w, (b + 0.5) * w, (c + 0.5) * w);
  CellList<3> cells;
  cells.build(x, domain, w);
  ASSERT_EQ(cells.cells_per_axis()[0], kCells);
  const double radius = 2.0 * w * (1.0 - 1e-9);
  for (Eigen::Index i : {Eigen::Index(0), Eigen::Index(1234), n - 1}) {
    int visits = 0, inside = 0;
    cells.for_each_candidate(x.col(i), radius, [&](std::int32_t j) {
      ++visits;
      if (domain.separation(x.col(i), x.col(j)).norm() < radius) ++inside;
    });
    EXPECT_EQ(visits, 105) << "particle " << i;
    // Every lattice point closer than 2w, none lost: 1 + 6 + 12 + 8 = 27.
    EXPECT_EQ(inside, 27) << "particle " << i;
  }
}

// A long thin box (a 3D shock tube) gets cells as small along its length as
// across it: the cap on the number of cells is on the total, 2N + 27, not
// (2N + 27)^(1/3) per axis, which made this tube's cells 40 spacings long.
TEST(NeighbourCells, ALongTubeGetsCellsOfTheAskedSizeAlongItsLength) {
  Domain<3> domain;
  domain.upper = Vec<3>(2.0, 0.05, 0.05);
  const double spacing = 0.005;
  const Eigen::Vector3i counts(400, 10, 10);  // 40000 particles
  const VecArray<3> x = sph::regular_lattice<3>(domain.lower, domain.upper, counts);
  CellList<3> cells;
  cells.build(x, domain, 2.0 * spacing);
  EXPECT_EQ(cells.cells_per_axis()[0], 200);  // 2 / 0.01
  EXPECT_EQ(cells.cells_per_axis()[1], 5);
  EXPECT_EQ(cells.cells_per_axis()[2], 5);
  // Asked for more than 2N + 27 cells, all axes shrink by one factor.
  cells.build(x, domain, 0.1 * spacing);
  const auto& c = cells.cells_per_axis();
  EXPECT_LE(double(c[0]) * c[1] * c[2], 2.0 * 40000 + 27);
  EXPECT_NEAR(double(c[0]) / c[1], 40.0, 2.0);  // still the box's aspect ratio
}

TEST(NeighbourEmpty, NoParticles) {
  Domain<3> domain;
  const VecArray<3> x(3, 0);
  const ScalarArray h(0);
  CellList<3> cells;
  cells.build(x, domain, 0.1);
  int visits = 0;
  cells.for_each_candidate(Vec<3>(0.5, 0.5, 0.5), [&](std::int32_t) { ++visits; });
  EXPECT_EQ(visits, 0);
  NeighbourList list;
  list.index.assign(5, 7);  // stale content must go
  sph::build_symmetric_neighbours(cells, x, h, kSupport, domain, list);
  EXPECT_EQ(list.offset.size(), 1u);
  EXPECT_EQ(list.total(), 0);
  EXPECT_TRUE(list.index.empty());
  EXPECT_EQ(sph::brute_force_neighbours(x, h, kSupport, domain, true).total(), 0);
}

TEST(NeighbourEmpty, OneParticle) {
  for (Boundary b : {Boundary::periodic, Boundary::open}) {
    Domain<2> domain;
    domain.boundary = {b, b};
    VecArray<2> x(2, 1);
    x.col(0) = Vec<2>(0.0, 1.0);  // a corner
    const ScalarArray h = ScalarArray::Constant(1, 0.2);
    CellList<2> cells;
    cells.build(x, domain, 0.4);
    std::vector<std::int32_t> visited;
    cells.for_each_candidate(x.col(0), [&](std::int32_t j) { visited.push_back(j); });
    EXPECT_EQ(visited, std::vector<std::int32_t>{0});  // itself, once
    NeighbourList list;
    sph::build_symmetric_neighbours(cells, x, h, kSupport, domain, list);
    EXPECT_EQ(list.offset, (std::vector<std::int64_t>{0, 0}));
    expect_matches_brute_force<2>(x, h, domain);
  }
}

TEST(NeighbourEmpty, RejectsSupportBeyondHalfPeriodicBox) {
  // Beyond L/2 on a periodic axis the minimum image is not unique.
  Domain<2> domain;
  domain.boundary[0] = Boundary::open;
  domain.upper = Vec<2>(3.0, 1.0);  // periodic y: H h <= 0.5
  const VecArray<2> x = random_positions<2>(domain, 50, 9);
  CellList<2> cells;
  cells.build(x, domain, 0.05);
  ScalarArray h = ScalarArray::Constant(50, 0.25);  // H h = 0.5: allowed
  NeighbourList list;
  EXPECT_NO_THROW(sph::build_symmetric_neighbours(cells, x, h, kSupport, domain, list));
  h[17] = 0.26;
  EXPECT_THROW(sph::build_symmetric_neighbours(cells, x, h, kSupport, domain, list),
               std::invalid_argument);
}

// ---------------------------------------------------------------------------

TEST(NeighbourThreads, SymmetricListIdenticalForOneAndTwoThreads) {
  Domain<3> domain;
  domain.boundary[2] = Boundary::open;
  const VecArray<3> x = random_positions<3>(domain, 4000, 13);
  ScalarArray h(4000);
  for (Eigen::Index i = 0; i < 4000; ++i) h[i] = 0.04 * std::pow(0.1, x(1, i));
  CellList<3> cells;
  cells.build(x, domain, kSupport * h.maxCoeff());
  const int threads = omp_get_max_threads();
  NeighbourList one, two;
  omp_set_num_threads(1);
  sph::build_symmetric_neighbours(cells, x, h, kSupport, domain, one);
  omp_set_num_threads(2);
  sph::build_symmetric_neighbours(cells, x, h, kSupport, domain, two);
  omp_set_num_threads(threads);
  EXPECT_EQ(one.offset, two.offset);
  EXPECT_EQ(one.index, two.index);  // the same order, not only the same sets
}

}  // namespace
