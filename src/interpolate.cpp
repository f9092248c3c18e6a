#include "sph/interpolate.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "sph/config.hpp"

namespace sph {

const std::vector<std::string>& map_fields() {
  static const std::vector<std::string> fields{"density", "pressure", "internal_energy", "speed"};
  return fields;
}

namespace {

template <int D>
double field_value(const Particles<D>& p, Eigen::Index j, int field) {
  switch (field) {
    case 1:
      return p.pressure[j];
    case 2:
      return p.internal_energy[j];
    default:
      return p.velocity.col(j).norm();
  }
}

}  // namespace

template <int D>
PixelMap interpolate_map(const Particles<D>& p, const Domain<D>& domain, const Kernel& kernel,
                         const std::string& field, int pixels, double slice_z) {
  const auto& fields = map_fields();
  const auto found = std::find(fields.begin(), fields.end(), field);
  if (found == fields.end()) {
    std::string known;
    for (const auto& f : fields) known += (known.empty() ? "" : ", ") + f;
    throw ConfigError("unknown map field '" + field + "'; known: " + known);
  }
  if constexpr (D == 1) {
    throw ConfigError("a map needs a 2D or 3D snapshot; a 1D run is plotted as a profile");
  } else {
    const int which = static_cast<int>(found - fields.begin());
    if (pixels < 1) throw ConfigError("map pixels must be at least 1");
    PixelMap map;
    map.field = field;
    map.x0 = domain.lower[0];
    map.x1 = domain.upper[0];
    map.y0 = domain.lower[1];
    map.y1 = domain.upper[1];
    const double lx = map.x1 - map.x0, ly = map.y1 - map.y0;
    const double pixel = std::max(lx, ly) / pixels;
    map.nx = std::max(1, static_cast<int>(std::lround(lx / pixel)));
    map.ny = std::max(1, static_cast<int>(std::lround(ly / pixel)));
    const double dx = lx / map.nx, dy = ly / map.ny;
    if constexpr (D == 3) {
      if (std::isnan(slice_z)) slice_z = 0.5 * (domain.lower[2] + domain.upper[2]);
      if (!(slice_z >= domain.lower[2] && slice_z <= domain.upper[2])) {
        std::ostringstream out;
        out << "map slice at z = " << slice_z << " is outside the box [" << domain.lower[2] << ", "
            << domain.upper[2] << "]";
        throw ConfigError(out.str());
      }
      map.slice_z = slice_z;
    }
    map.values.assign(static_cast<std::size_t>(map.nx) * map.ny, 0.0);
    // Scatter: each particle adds to the pixels within its support. Periodic
    // axes wrap the pixel index, so a particle near an edge shows on both.
    for (Eigen::Index j = 0; j < p.size(); ++j) {
      const double h = p.smoothing_length[j], radius = kernel.support() * h;
      double dz2 = 0;
      if constexpr (D == 3) {
        Eigen::Matrix<double, D, 1> at = p.position.col(j);
        at[2] = slice_z;
        const double dz = domain.separation(at, p.position.col(j))[2];
        dz2 = dz * dz;
        if (dz2 >= radius * radius) continue;
      }
      const double weight =
          which == 0 ? p.mass[j] : p.mass[j] / p.density[j] * field_value(p, j, which);
      const double xj = p.position(0, j), yj = p.position(1, j);
      const int ix0 = static_cast<int>(std::floor((xj - radius - map.x0) / dx));
      const int ix1 = static_cast<int>(std::floor((xj + radius - map.x0) / dx));
      const int iy0 = static_cast<int>(std::floor((yj - radius - map.y0) / dy));
      const int iy1 = static_cast<int>(std::floor((yj + radius - map.y0) / dy));
      for (int iy = iy0; iy <= iy1; ++iy) {
        int wy = iy;
        if (domain.periodic(1))
          wy = ((iy % map.ny) + map.ny) % map.ny;
        else if (iy < 0 || iy >= map.ny)
          continue;
        // Distances from the unwrapped pixel centre: the particle's own image.
        const double ry = map.y0 + (iy + 0.5) * dy - yj;
        for (int ix = ix0; ix <= ix1; ++ix) {
          int wx = ix;
          if (domain.periodic(0))
            wx = ((ix % map.nx) + map.nx) % map.nx;
          else if (ix < 0 || ix >= map.nx)
            continue;
          const double rx = map.x0 + (ix + 0.5) * dx - xj;
          const double r2 = rx * rx + ry * ry + dz2;
          if (r2 >= radius * radius) continue;
          map.values[static_cast<std::size_t>(wy) * map.nx + wx] +=
              weight * kernel.W(std::sqrt(r2), h);
        }
      }
    }
    return map;
  }
}

template PixelMap interpolate_map<1>(const Particles<1>&, const Domain<1>&, const Kernel&,
                                     const std::string&, int, double);
template PixelMap interpolate_map<2>(const Particles<2>&, const Domain<2>&, const Kernel&,
                                     const std::string&, int, double);
template PixelMap interpolate_map<3>(const Particles<3>&, const Domain<3>&, const Kernel&,
                                     const std::string&, int, double);

}  // namespace sph
