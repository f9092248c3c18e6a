// The array types every module shares: a D-vector, a D×N matrix whose column
// i is particle i, and N-vectors of scalars and IDs. Kept apart so that the
// low layers (kernel, neighbours, density, hydro, effects) need nothing else.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace sph {

template <int D>
using Vec = Eigen::Matrix<double, D, 1>;

template <int D>
using VecArray = Eigen::Matrix<double, D, Eigen::Dynamic>;  // column i: particle i

using ScalarArray = Eigen::VectorXd;
using IdArray = Eigen::Matrix<std::int64_t, Eigen::Dynamic, 1>;

}  // namespace sph
