// The ORB partition of a distributed run (include/sph/parallel/partition.hpp):
// it needs no MPI, so the default build checks it.
#include <gtest/gtest.h>

#include <random>

#include "sph/parallel/partition.hpp"

namespace sph {
namespace {

VecArray<3> random_points(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  VecArray<3> x(3, n);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) x(k, i) = u(rng) * (k == 0 ? 2.0 : 1.0);
  return x;
}

Domain<3> long_box() {
  Domain<3> d;
  d.upper << 2.0, 1.0, 1.0;
  return d;
}

TEST(Partition, EqualWorkGivesCountsWithinOneOfEqual) {
  const Domain<3> domain = long_box();
  const VecArray<3> x = random_points(1000, 3);
  for (int ranks = 1; ranks <= 7; ++ranks) {
    const Partition<3> partition(domain, x, std::vector<double>(1000, 1.0), ranks);
    std::vector<int> count(ranks, 0);
    for (int i = 0; i < 1000; ++i) ++count[partition.owner(x.col(i))];
    // The cut after m particles gives each side its share of the ranks to
    // within one particle per level of cuts (ceil log2 ranks levels).
    const double share = 1000.0 / ranks;
    for (int r = 0; r < ranks; ++r) EXPECT_NEAR(count[r], share, 3.0) << ranks << " ranks";
  }
}

TEST(Partition, WorkNotCountIsShared) {
  // Particles in the left half of the box cost three times those in the
  // right: the cut must share the work, not the count (a count cut would
  // give rank 0 three quarters of the work). The cut stops within one
  // particle of the share, and one particle is at most 3/4000 of the work.
  const Domain<3> domain = long_box();
  const VecArray<3> x = random_points(2000, 5);
  std::vector<double> work(2000);
  for (int i = 0; i < 2000; ++i) work[i] = x(0, i) < 1.0 ? 3.0 : 1.0;
  const Partition<3> partition(domain, x, work, 2);
  double below = 0, total = 0;
  for (int i = 0; i < 2000; ++i) {
    total += work[i];
    if (partition.owner(x.col(i)) == 0) below += work[i];
  }
  EXPECT_NEAR(below / total, 0.5, 3.0 / 4000.0);
}

TEST(Partition, BoxesTileThePeriodicBoxAndOwnersMatchThem) {
  const Domain<3> domain = long_box();
  const VecArray<3> x = random_points(500, 7);
  const Partition<3> partition(domain, x, std::vector<double>(500, 1.0), 4);
  double volume = 0;
  for (int r = 0; r < 4; ++r) {
    const Box<3>& b = partition.box(r);
    volume += (b.upper[0] - b.lower[0]) * (b.upper[1] - b.lower[1]) * (b.upper[2] - b.lower[2]);
  }
  EXPECT_DOUBLE_EQ(volume, 2.0);
  const VecArray<3> probe = random_points(2000, 11);
  for (int i = 0; i < 2000; ++i) {
    const int r = partition.owner(probe.col(i));
    EXPECT_EQ(distance_to_box(domain, Vec<3>(probe.col(i)), partition.box(r)), 0.0);
  }
}

TEST(Partition, AsManyRanksAsParticlesGivesOneEach) {
  const Domain<3> domain = long_box();
  const VecArray<3> x = random_points(5, 13);
  const Partition<3> partition(domain, x, std::vector<double>(5, 1.0), 5);
  std::vector<int> count(5, 0);
  for (int i = 0; i < 5; ++i) ++count[partition.owner(x.col(i))];
  for (int r = 0; r < 5; ++r) EXPECT_EQ(count[r], 1);
}

TEST(Partition, DistanceToABoxSeesThePeriodicImage) {
  const Domain<3> domain = long_box();  // periodic on every axis
  Box<3> box;
  box.lower = {0.0, 0.0, 0.0};
  box.upper = {0.5, 1.0, 1.0};
  // x = 1.9 is 0.1 from the box through the wrap at x = 2 = 0.
  EXPECT_NEAR(distance_to_box(domain, Vec<3>(1.9, 0.5, 0.5), box), 0.1, 1e-12);
  Domain<3> open = domain;
  open.boundary[0] = Boundary::open;
  EXPECT_NEAR(distance_to_box(open, Vec<3>(1.9, 0.5, 0.5), box), 1.4, 1e-12);
}

}  // namespace
}  // namespace sph
