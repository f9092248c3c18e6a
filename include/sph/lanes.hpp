// Sums over a particle's neighbours in fixed lanes: kLanes partial sums,
// lane l taking terms l, l + kLanes, ..., added in one fixed order at the
// end. The loops vectorise (one lane per SIMD slot), and the result does not
// depend on how, or whether, the compiler vectorises them: no reassociation
// is left to it. Each particle's sum is made by one thread, so results stay
// bitwise independent of the thread count.
#pragma once

#include <array>

namespace sph {

inline constexpr int kLanes = 8;

// n rounded up to whole lanes: the arrays the pair loops fill are padded to
// this with terms that add zero.
inline constexpr int padded_to_lanes(int n) {
  return (n + kLanes - 1) / kLanes * kLanes;
}

using Lanes = std::array<double, kLanes>;

inline double sum_lanes(const Lanes& a) {
  return ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]));
}

inline double max_lanes(const Lanes& a) {
  double m = a[0];
  for (int l = 1; l < kLanes; ++l) m = a[l] > m ? a[l] : m;
  return m;
}

}  // namespace sph
