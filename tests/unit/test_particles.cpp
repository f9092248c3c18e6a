#include <gtest/gtest.h>

#include <numeric>

#include "sph/particles.hpp"

namespace sph {
namespace {

// Every allocated field moves with its particle, and the optional fields
// left empty stay empty.
TEST(Particles, ReorderMovesEveryFieldWithItsParticle) {
  Particles<2> p(5);
  p.alpha.resize(5);
  for (Eigen::Index i = 0; i < 5; ++i) {
    p.position.col(i) << i, 10.0 + i;
    p.mass[i] = 100.0 + i;
    p.id[i] = 1000 + i;
    p.alpha[i] = 0.5 * i;
  }
  p.reorder({4, 2, 0, 1, 3});
  const int from[] = {4, 2, 0, 1, 3};
  for (Eigen::Index r = 0; r < 5; ++r) {
    EXPECT_EQ(p.position(0, r), from[r]);
    EXPECT_EQ(p.position(1, r), 10.0 + from[r]);
    EXPECT_EQ(p.mass[r], 100.0 + from[r]);
    EXPECT_EQ(p.id[r], 1000 + from[r]);
    EXPECT_EQ(p.alpha[r], 0.5 * from[r]);
  }
  EXPECT_EQ(p.velocity_curl.size(), 0);
  EXPECT_EQ(p.size(), 5);
}

// The distributed run sorts each rank's particles by ID with it (and the
// gathered whole for a snapshot). It used to size each per-particle vector
// as N x N before shrinking it: a 2-rank Sedov at 64^3 died with bad_alloc
// at its first snapshot. N x N doubles here would be 8.8 TB.
TEST(Particles, ReorderOfAMillionParticlesNeedsOnlyTheirOwnMemory) {
  const Eigen::Index n = Eigen::Index(1) << 20;
  Particles<3> p(n);
  std::iota(p.id.data(), p.id.data() + n, std::int64_t(0));
  std::vector<std::int32_t> reversed(static_cast<std::size_t>(n));
  for (Eigen::Index r = 0; r < n; ++r) reversed[r] = static_cast<std::int32_t>(n - 1 - r);
  p.reorder(reversed);
  ASSERT_EQ(p.size(), n);
  EXPECT_EQ(p.id[0], n - 1);
  EXPECT_EQ(p.id[n - 1], 0);
}

}  // namespace
}  // namespace sph
