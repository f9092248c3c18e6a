// x^N for an exponent known at compile time, by repeated products. The
// per-particle loops (σ/h^D, σ/h^(D+1), the density root's h^D) used
// std::pow, which calls libm: 3-4% of a whole 3D run. The products round
// N-1 times instead of once, a change at round-off only.
#pragma once

namespace sph {

template <int N>
constexpr double power(double x) {
  static_assert(N >= 0, "power<N> takes a non-negative exponent");
  double result = 1.0;
  for (int k = 0; k < N; ++k) result *= x;
  return result;
}

}  // namespace sph
