// SPH interpolation of a snapshot onto a regular grid of pixels, with the
// run's own kernel and smoothing lengths: A(x) = Σ_j m_j/ρ_j A_j W(|x - x_j|, h_j)
// (Monaghan 1992, eq. 2.3), and for the density Σ_j m_j W(|x - x_j|, h_j).
// A 2D run gives a map of its box; a 3D run the slice at one height of its
// third axis. This is what tools/plot draws, so a picture shows what the
// code computes rather than a reader's own kernel.
#pragma once

#include <string>
#include <vector>

#include "sph/domain.hpp"
#include "sph/kernel.hpp"
#include "sph/particles.hpp"

namespace sph {

struct PixelMap {
  std::string field;
  int nx = 0, ny = 0;
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;  // the box's first two axes
  double slice_z = 0;                     // 3D only: height of the slice
  std::vector<double> values;             // row-major: values[iy * nx + ix]
};

// The fields a map can show.
const std::vector<std::string>& map_fields();

// `pixels` along the longer side; `slice_z` is used in 3D (NaN: the middle
// of the box). Throws ConfigError for an unknown field, D == 1, or a slice
// outside the box.
template <int D>
PixelMap interpolate_map(const Particles<D>& p, const Domain<D>& domain, const Kernel& kernel,
                         const std::string& field, int pixels, double slice_z);

}  // namespace sph
