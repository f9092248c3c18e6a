// Unit tests of the smoothing kernels (include/sph/kernel.hpp), parameterised
// over every kernel in Kernel::names() and every dimension 1, 2, 3. Test names
// read e.g. KernelShape.PositiveOnSupport/cubic_spline_3D.
//
// The checks are independent of the kernel's own machinery where that matters:
// the unit integral and second moment use a Gauss-Legendre rule computed here,
// not the exact polynomial integration that produced sigma; the shapes are
// compared with the factored textbook definitions evaluated in long double;
// the normalisations with published closed forms.
//
// Tolerances near the support edge are stated against round-off of the
// kernel's polynomial evaluation; the test at the end checks the strict
// behaviour near the support that evaluation in powers of (H - q) gives.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sph/kernel.hpp"
#include "sph/problems.hpp"

namespace {

using sph::Kernel;
constexpr double kPi = std::numbers::pi;

struct KernelCase {
  std::string name;
  int dimension;
};

std::vector<KernelCase> all_cases() {
  std::vector<KernelCase> cases;
  for (const auto& name : Kernel::names())
    for (int d = 1; d <= 3; ++d) cases.push_back({name, d});
  return cases;
}

std::string case_name(const testing::TestParamInfo<KernelCase>& info) {
  return info.param.name + "_" + std::to_string(info.param.dimension) + "D";
}

// ---------------------------------------------------------------------------
// Independent references.

// Gauss-Legendre nodes and weights on [-1, 1], by Newton iteration on P_n.
struct GaussLegendre {
  std::vector<double> nodes, weights;
  explicit GaussLegendre(int n) {
    for (int i = 1; i <= n; ++i) {
      double x = std::cos(kPi * (i - 0.25) / (n + 0.5));
      double dp = 0.0;
      for (int iteration = 0; iteration < 100; ++iteration) {
        double p0 = 1.0, p1 = x;
        for (int k = 2; k <= n; ++k) {
          const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = n * (x * p1 - p0) / (x * x - 1.0);
        const double step = p1 / dp;
        x -= step;
        if (std::abs(step) < 1e-16) break;
      }
      nodes.push_back(x);
      weights.push_back(2.0 / ((1.0 - x * x) * dp * dp));
    }
  }
  // Composite rule: `panels` equal panels on [a, b].
  template <class F>
  double integrate(F&& f, double a, double b, int panels = 4) const {
    double sum = 0.0;
    const double width = (b - a) / panels;
    for (int p = 0; p < panels; ++p) {
      const double mid = a + (p + 0.5) * width, half = 0.5 * width;
      for (std::size_t i = 0; i < nodes.size(); ++i)
        sum += weights[i] * half * f(mid + half * nodes[i]);
    }
    return sum;
  }
};

double sphere_surface(int d) {
  return d == 1 ? 2.0 : (d == 2 ? 2.0 * kPi : 4.0 * kPi);
}

// ∫_0^H w(q) q^power dq, panel by panel between the kernel's knots.
double radial_moment(const Kernel& k, int power) {
  static const GaussLegendre rule(10);
  double sum = 0.0;
  const auto& knots = k.knots();
  for (std::size_t i = 0; i + 1 < knots.size(); ++i)
    sum += rule.integrate([&](double q) { return k.w(q) * std::pow(q, power); }, knots[i],
                          knots[i + 1]);
  return sum;
}

long double integer_power(long double x, int n) {
  long double p = 1.0L;
  for (int i = 0; i < n; ++i) p *= x;
  return p;
}
long double positive_power(long double x, int n) {
  return x > 0.0L ? integer_power(x, n) : 0.0L;
}

// The textbook definitions in factored form (Monaghan & Lattanzio 1985 M4;
// Schoenberg M5/M6; Wendland 1995 with x = q/2 as in Dehnen & Aly 2012).
long double reference_w(const std::string& name, int d, long double q) {
  if (name == "cubic_spline")
    return 0.25L * positive_power(2.0L - q, 3) - positive_power(1.0L - q, 3);
  if (name == "quartic_spline")
    return positive_power(2.5L - q, 4) - 5.0L * positive_power(1.5L - q, 4) +
           10.0L * positive_power(0.5L - q, 4);
  if (name == "quintic_spline")
    return positive_power(3.0L - q, 5) - 6.0L * positive_power(2.0L - q, 5) +
           15.0L * positive_power(1.0L - q, 5);
  const long double x = q / 2.0L;
  if (x >= 1.0L) return 0.0L;
  const long double u = 1.0L - x;
  if (name == "wendland_c2")
    return d == 1 ? integer_power(u, 3) * (1 + 3 * x) : integer_power(u, 4) * (1 + 4 * x);
  if (name == "wendland_c4")
    return d == 1 ? integer_power(u, 5) * (1 + 5 * x + 8 * x * x)
                  : integer_power(u, 6) * (1 + 6 * x + 35.0L / 3.0L * x * x);
  if (name == "wendland_c6")
    return d == 1 ? integer_power(u, 7) * (1 + 7 * x + 19 * x * x + 21 * x * x * x)
                  : integer_power(u, 8) * (1 + 8 * x + 25 * x * x + 32 * x * x * x);
  throw std::logic_error("no reference for " + name);
}

// Published normalisations for w as defined above (support H = 2 for Wendland).
double published_sigma(const std::string& name, int d) {
  const double table[6][3] = {
      {2.0 / 3.0, 10.0 / (7.0 * kPi), 1.0 / kPi},                   // cubic M4
      {1.0 / 24.0, 96.0 / (1199.0 * kPi), 1.0 / (20.0 * kPi)},      // quartic M5
      {1.0 / 120.0, 7.0 / (478.0 * kPi), 1.0 / (120.0 * kPi)},      // quintic M6
      {5.0 / 8.0, 7.0 / (4.0 * kPi), 21.0 / (16.0 * kPi)},          // Wendland C2
      {3.0 / 4.0, 9.0 / (4.0 * kPi), 495.0 / (256.0 * kPi)},        // Wendland C4
      {55.0 / 64.0, 78.0 / (28.0 * kPi), 1365.0 / (512.0 * kPi)}};  // Wendland C6
  const auto& names = Kernel::names();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) throw std::logic_error("no published sigma for " + name);
  return table[it - names.begin()][d - 1];
}

// Dense samples of [0, H): uniform, plus a geometric approach to every knot
// from both sides, so the tails near the support are well covered.
std::vector<double> dense_samples(const Kernel& k, int uniform = 20000) {
  std::vector<double> q;
  const double H = k.support();
  for (int i = 0; i < uniform; ++i) q.push_back(H * i / uniform);
  for (std::size_t j = 1; j < k.knots().size(); ++j) {
    const double knot = k.knots()[j];
    for (int e = 2; e <= 45; ++e) {
      q.push_back(knot - std::ldexp(1.0, -e));
      if (j + 1 < k.knots().size()) q.push_back(knot + std::ldexp(1.0, -e));
    }
  }
  std::sort(q.begin(), q.end());
  q.erase(std::unique(q.begin(), q.end()), q.end());
  while (!q.empty() && q.back() >= H) q.pop_back();
  return q;
}

template <class F>
double max_abs_on_support(const Kernel& k, F&& f) {
  double m = 0.0;
  for (int i = 0; i <= 4000; ++i) m = std::max(m, std::abs(f(k.support() * i / 4000.0)));
  return m;
}

// ---------------------------------------------------------------------------
// Fixtures: one per suite, all over the same 18 cases.

class KernelCaseTest : public testing::TestWithParam<KernelCase> {
 protected:
  KernelCaseTest() : kernel_(Kernel::from_name(GetParam().name, GetParam().dimension)) {}
  int dim() const { return GetParam().dimension; }
  std::string label() const { return GetParam().name + "_" + std::to_string(dim()) + "D"; }
  const Kernel kernel_;
};

class KernelNormalisation : public KernelCaseTest {};
class KernelShape : public KernelCaseTest {};
class KernelSupport : public KernelCaseTest {};
class KernelSymmetry : public KernelCaseTest {};
class KernelDerivatives : public KernelCaseTest {};
class KernelDeltaProperty : public KernelCaseTest {};
class KernelKnownValues : public KernelCaseTest {};
class KernelNearSupportRoundoff : public KernelCaseTest {};
class KernelDefaultEta : public KernelCaseTest {};

#define SPH_ALL_KERNEL_CASES(suite) \
  INSTANTIATE_TEST_SUITE_P(, suite, testing::ValuesIn(all_cases()), case_name)

SPH_ALL_KERNEL_CASES(KernelNormalisation);
SPH_ALL_KERNEL_CASES(KernelShape);
SPH_ALL_KERNEL_CASES(KernelDefaultEta);
SPH_ALL_KERNEL_CASES(KernelSupport);
SPH_ALL_KERNEL_CASES(KernelSymmetry);
SPH_ALL_KERNEL_CASES(KernelDerivatives);
SPH_ALL_KERNEL_CASES(KernelDeltaProperty);
SPH_ALL_KERNEL_CASES(KernelKnownValues);
SPH_ALL_KERNEL_CASES(KernelNearSupportRoundoff);

// ---------------------------------------------------------------------------
// 1. Normalisation, by a quadrature independent of the kernel's own integration.

TEST_P(KernelNormalisation, UnitIntegralByGaussLegendre) {
  const double integral =
      kernel_.normalisation() * sphere_surface(dim()) * radial_moment(kernel_, dim() - 1);
  EXPECT_NEAR(integral, 1.0, 1e-10);
}

TEST_P(KernelNormalisation, UnitIntegralOfDimensionalW) {
  // The same integral of W(r, h) itself for a non-trivial h: checks the h^-D.
  static const GaussLegendre rule(10);
  const double h = 0.37;
  double sum = 0.0;
  const auto& knots = kernel_.knots();
  for (std::size_t i = 0; i + 1 < knots.size(); ++i)
    sum += rule.integrate([&](double r) { return kernel_.W(r, h) * std::pow(r, dim() - 1); },
                          knots[i] * h, knots[i + 1] * h);
  EXPECT_NEAR(sphere_surface(dim()) * sum, 1.0, 1e-10);
}

TEST_P(KernelNormalisation, StandardDeviationMatchesSecondMoment) {
  const double variance =
      kernel_.normalisation() * sphere_surface(dim()) * radial_moment(kernel_, dim() + 1) / dim();
  EXPECT_GT(kernel_.standard_deviation(), 0.0);
  EXPECT_NEAR(kernel_.standard_deviation(), std::sqrt(variance), 1e-12);
}

// ---------------------------------------------------------------------------
// 2-4. Shape: definition, positivity, monotonicity, continuity.

TEST_P(KernelShape, MatchesFactoredDefinition) {
  const double w0 = kernel_.w(0.0), tolerance = 1e-12 * w0;
  double worst = 0.0, worst_q = 0.0;
  for (double q : dense_samples(kernel_)) {
    const double error =
        std::abs(kernel_.w(q) - static_cast<double>(reference_w(GetParam().name, dim(), q)));
    if (error > worst) worst = error, worst_q = q;
  }
  EXPECT_LE(worst, tolerance) << "worst |w - reference| at q = " << worst_q;
  EXPECT_NEAR(w0, static_cast<double>(reference_w(GetParam().name, dim(), 0.0L)), 1e-14 * w0);
}

// The pair loops evaluate the kernel in batches (every piece for every q,
// keeping the one q falls in): they must see exactly the pointwise values,
// at the knots, at 0, at H and beyond it included.
TEST_P(KernelShape, BatchFormsMatchPointwiseBitForBit) {
  std::vector<double> q = dense_samples(kernel_);
  for (double knot : kernel_.knots()) {
    q.push_back(knot);
    q.push_back(std::nextafter(knot, 0.0));
    q.push_back(std::nextafter(knot, 10.0));
  }
  q.push_back(1.5 * kernel_.support());
  constexpr int kBatch = Kernel::kBatch;
  std::vector<double> w(kBatch), dw(kBatch);
  int mismatches = 0;
  double first_bad = -1.0;
  for (std::size_t start = 0; start < q.size(); start += kBatch) {
    const int n = static_cast<int>(std::min<std::size_t>(kBatch, q.size() - start));
    kernel_.w_batch(q.data() + start, w.data(), n);
    kernel_.dw_dq_batch(q.data() + start, dw.data(), n);
    for (int s = 0; s < n; ++s) {
      const double qs = q[start + s];
      if (w[s] != kernel_.w(qs) || dw[s] != kernel_.dw_dq(qs)) {
        if (mismatches++ == 0) first_bad = qs;
      }
    }
  }
  EXPECT_EQ(mismatches, 0) << "first at q = " << first_bad;
}

TEST_P(KernelShape, PositiveOnSupport) {
  // w > 0 wherever the exact w is above round-off; below that (the last few
  // per cent of the Wendland C6 support) |w| must still be round-off small.
  const double w0 = kernel_.w(0.0), floor = 1e-12 * w0;
  int failures = 0;
  double first = -1.0;
  for (double q : dense_samples(kernel_)) {
    const double exact = static_cast<double>(reference_w(GetParam().name, dim(), q));
    const double w = kernel_.w(q);
    const bool ok = exact > floor ? w > 0.0 : w > -floor;
    if (!ok && failures++ == 0) first = q;
  }
  EXPECT_EQ(failures, 0) << "first failure at q = " << first;
  EXPECT_GT(kernel_.w(0.0), 0.0);
}

TEST_P(KernelShape, MonotoneDecreasing) {
  const double w0 = kernel_.w(0.0), w_noise = 1e-12 * w0;
  const double dw_noise =
      1e-11 * max_abs_on_support(kernel_, [&](double q) { return kernel_.dw_dq(q); });
  const auto q = dense_samples(kernel_);
  int rises = 0, positive_slopes = 0, not_strict = 0;
  double first_rise = -1.0, first_slope = -1.0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    if (kernel_.dw_dq(q[i]) > dw_noise && positive_slopes++ == 0) first_slope = q[i];
    if (i + 1 == q.size()) break;
    const double w_a = kernel_.w(q[i]), w_b = kernel_.w(q[i + 1]);
    if (w_b > w_a + w_noise && rises++ == 0) first_rise = q[i];
    // Where the exact drop is well above round-off the computed one must be real.
    const double exact_drop = static_cast<double>(reference_w(GetParam().name, dim(), q[i]) -
                                                  reference_w(GetParam().name, dim(), q[i + 1]));
    if (exact_drop > 4.0 * w_noise && !(w_b < w_a)) ++not_strict;
  }
  EXPECT_EQ(rises, 0) << "w increases after q = " << first_rise;
  EXPECT_EQ(positive_slopes, 0) << "dw/dq > 0 at q = " << first_slope;
  EXPECT_EQ(not_strict, 0);
}

TEST_P(KernelShape, ContinuousAtKnotsAndSupport) {
  const double scale = kernel_.w(0.0), tolerance = 1e-12 * scale;
  const auto& knots = kernel_.knots();
  for (std::size_t j = 1; j < knots.size(); ++j) {
    const double q = knots[j];
    SCOPED_TRACE("knot q = " + std::to_string(q));
    EXPECT_NEAR(kernel_.w(q), kernel_.w_left(q), tolerance);
    EXPECT_NEAR(kernel_.dw_dq(q), kernel_.dw_dq_left(q), tolerance);
    EXPECT_NEAR(kernel_.d2w_dq2(q), kernel_.d2w_dq2_left(q), tolerance);
  }
  // At the support the right limits are exactly zero.
  EXPECT_EQ(kernel_.w(kernel_.support()), 0.0);
  EXPECT_EQ(kernel_.dw_dq(kernel_.support()), 0.0);
  EXPECT_EQ(kernel_.d2w_dq2(kernel_.support()), 0.0);
  // Smooth at the origin: w'(0) = 0, so ∇W is continuous through r = 0.
  EXPECT_NEAR(kernel_.dw_dq(0.0), 0.0, tolerance);
  EXPECT_LT(kernel_.d2w_dq2(0.0), 0.0);
}

TEST_P(KernelShape, KnotsStartAtZeroAndEndAtSupport) {
  const auto& knots = kernel_.knots();
  ASSERT_GE(knots.size(), 2u);
  EXPECT_EQ(knots.front(), 0.0);
  EXPECT_EQ(knots.back(), kernel_.support());
  EXPECT_TRUE(std::is_sorted(knots.begin(), knots.end()));
  EXPECT_EQ(std::adjacent_find(knots.begin(), knots.end()), knots.end());
  EXPECT_EQ(kernel_.name(), GetParam().name);
  EXPECT_EQ(kernel_.dimension(), dim());
}

// ---------------------------------------------------------------------------
// 5. Compact support.

template <int D>
void expect_zero_beyond_support(const Kernel& k) {
  using Vector = Eigen::Matrix<double, D, 1>;
  const double H = k.support();
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> log_h(-3.0, 3.0);
  auto expect_all_zero = [&](double r, double h, const Vector& r_vec) {
    SCOPED_TRACE("r = " + std::to_string(r) + ", h = " + std::to_string(h));
    EXPECT_EQ(k.W(r, h), 0.0);
    EXPECT_EQ(k.dW_dr(r, h), 0.0);
    EXPECT_EQ(k.dW_dh(r, h), 0.0);
    EXPECT_EQ(k.gradient_factor(r, 1.0 / h), 0.0);
    double W = -1.0, dW_dh = -1.0;
    k.density_terms(r, 1.0 / h, W, dW_dh);
    EXPECT_EQ(W, 0.0);
    EXPECT_EQ(dW_dh, 0.0);
    EXPECT_TRUE((k.gradient<D>(r_vec, h).array() == 0.0).all());
  };
  // Exactly r = H h: dyadic h so that H h, r / h and r * (1/h) are all exact.
  for (int e = -6; e <= 6; ++e) {
    const double h = std::ldexp(1.0, e);
    Vector axis = Vector::Zero();
    axis[0] = H * h;
    expect_all_zero(H * h, h, axis);
    expect_all_zero(H * h, h, -axis);
  }
  // Strictly beyond, random h and directions.
  for (int trial = 0; trial < 200; ++trial) {
    const double h = std::pow(10.0, log_h(rng));
    for (double excess : {1e-12, 1e-6, 1e-2, 0.5, 3.0}) {
      Vector direction;
      for (int i = 0; i < D; ++i) direction[i] = normal(rng);
      const Vector r_vec = direction.normalized() * (H * h * (1.0 + excess));
      expect_all_zero(r_vec.norm(), h, r_vec);
    }
  }
}

TEST_P(KernelSupport, ZeroAtAndBeyondSupport) {
  switch (dim()) {
    case 1:
      expect_zero_beyond_support<1>(kernel_);
      break;
    case 2:
      expect_zero_beyond_support<2>(kernel_);
      break;
    default:
      expect_zero_beyond_support<3>(kernel_);
      break;
  }
}

TEST_P(KernelSupport, NonZeroJustInside) {
  for (double h : {0.01, 1.0, 7.0}) {
    EXPECT_GT(kernel_.W(0.9 * kernel_.support() * h, h), 0.0);
    EXPECT_LT(kernel_.dW_dr(0.9 * kernel_.support() * h, h), 0.0);
  }
}

// ---------------------------------------------------------------------------
// 6-7. Isotropy and antisymmetry of the gradient.

template <int D>
Eigen::Matrix<double, D, D> random_orthogonal(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  if constexpr (D == 1) {
    return Eigen::Matrix<double, 1, 1>::Constant(-1.0);  // the only non-trivial isometry
  } else if constexpr (D == 2) {
    return Eigen::Rotation2Dd(std::uniform_real_distribution<double>(0.0, 2.0 * kPi)(rng))
        .toRotationMatrix();
  } else {
    Eigen::Quaterniond rotation(normal(rng), normal(rng), normal(rng), normal(rng));
    return rotation.normalized().toRotationMatrix();
  }
}

template <int D>
void expect_isotropic(const Kernel& k) {
  using Vector = Eigen::Matrix<double, D, 1>;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> radius(0.0, 1.1);
  for (double h : {0.3, 1.0, 4.0}) {
    const double W_scale = k.W(0.0, h);
    const double grad_scale = max_abs_on_support(k, [&](double q) { return k.dW_dr(q * h, h); });
    for (int trial = 0; trial < 300; ++trial) {
      Vector r_vec;
      for (int i = 0; i < D; ++i) r_vec[i] = normal(rng);
      r_vec = r_vec.normalized() * (radius(rng) * k.support() * h);
      const auto R = random_orthogonal<D>(rng);
      const Vector rotated = R * r_vec;
      EXPECT_NEAR(k.W(rotated.norm(), h), k.W(r_vec.norm(), h), 1e-12 * W_scale);
      const Vector g = k.gradient<D>(r_vec, h), g_rotated = k.gradient<D>(rotated, h);
      EXPECT_NEAR(g_rotated.norm(), g.norm(), 1e-12 * grad_scale);
      EXPECT_LE((g_rotated - R * g).norm(), 1e-12 * grad_scale);  // ∇W rotates with r
    }
  }
}

TEST_P(KernelSymmetry, IsotropicUnderRandomRotations) {
  switch (dim()) {
    case 1:
      expect_isotropic<1>(kernel_);
      break;
    case 2:
      expect_isotropic<2>(kernel_);
      break;
    default:
      expect_isotropic<3>(kernel_);
      break;
  }
}

template <int D>
void expect_antisymmetric_gradient(const Kernel& k) {
  using Vector = Eigen::Matrix<double, D, 1>;
  std::mt19937_64 rng(17);
  const double h = 0.8;
  std::uniform_real_distribution<double> coordinate(0.0, 1.2 * k.support() * h);
  const double grad_scale = max_abs_on_support(k, [&](double q) { return k.dW_dr(q * h, h); });
  int interacting = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    Vector ra, rb;
    for (int i = 0; i < D; ++i) ra[i] = coordinate(rng), rb[i] = coordinate(rng);
    const Vector grad_a = k.gradient<D>(ra - rb, h);              // ∇_a W(r_a - r_b)
    const Vector grad_b = -k.gradient<D>(rb - ra, h);             // -∇_b W(r_a - r_b)
    for (int i = 0; i < D; ++i) EXPECT_EQ(grad_a[i], grad_b[i]);  // bitwise: no round-off at all
    if (grad_a.squaredNorm() > 0.0) {
      ++interacting;
      // dW/dr <= 0: ∇_a W points from a towards b (up to the round-off near H).
      EXPECT_LE(grad_a.dot(ra - rb), 1e-11 * grad_scale * (ra - rb).norm());
    }
  }
  EXPECT_GT(interacting, 200);
}

TEST_P(KernelSymmetry, GradientAntisymmetricInPair) {
  switch (dim()) {
    case 1:
      expect_antisymmetric_gradient<1>(kernel_);
      break;
    case 2:
      expect_antisymmetric_gradient<2>(kernel_);
      break;
    default:
      expect_antisymmetric_gradient<3>(kernel_);
      break;
  }
}

// ---------------------------------------------------------------------------
// 8. Derivatives.

TEST_P(KernelDerivatives, ShapeDerivativesMatchFiniteDifferences) {
  const double H = kernel_.support(), step = 1e-5;
  const double dw_scale = max_abs_on_support(kernel_, [&](double q) { return kernel_.dw_dq(q); });
  const double d2w_scale =
      max_abs_on_support(kernel_, [&](double q) { return kernel_.d2w_dq2(q); });
  for (int i = 1; i < 500; ++i) {
    const double q = 1.05 * H * i / 500.0 + 1e-4;  // beyond H too; C2 kernels, so knots are fine
    const double dw_fd = (kernel_.w(q + step) - kernel_.w(q - step)) / (2.0 * step);
    const double d2w_fd = (kernel_.dw_dq(q + step) - kernel_.dw_dq(q - step)) / (2.0 * step);
    EXPECT_NEAR(kernel_.dw_dq(q), dw_fd, 1e-7 * dw_scale) << "q = " << q;
    // w''' jumps at the knots, so the difference of w' is only O(step) there.
    const bool near_knot =
        std::any_of(kernel_.knots().begin(), kernel_.knots().end(),
                    [&](double knot) { return std::abs(q - knot) < 2.0 * step; });
    if (!near_knot) {
      EXPECT_NEAR(kernel_.d2w_dq2(q), d2w_fd, 1e-7 * d2w_scale) << "q = " << q;
    }
  }
}

TEST_P(KernelDerivatives, DimensionalDerivativesMatchFiniteDifferences) {
  std::mt19937_64 rng(23);
  for (double h : {0.05, 1.0, 3.7}) {
    std::uniform_real_distribution<double> radius(0.0, 1.05 * kernel_.support() * h);
    const double dr_scale =
        max_abs_on_support(kernel_, [&](double q) { return kernel_.dW_dr(q * h, h); });
    const double dh_scale =
        max_abs_on_support(kernel_, [&](double q) { return kernel_.dW_dh(q * h, h); });
    const double step = 1e-5 * h;
    for (int trial = 0; trial < 300; ++trial) {
      const double r = radius(rng);
      const double dr_fd = (kernel_.W(r + step, h) - kernel_.W(r - step, h)) / (2.0 * step);
      const double dh_fd = (kernel_.W(r, h + step) - kernel_.W(r, h - step)) / (2.0 * step);
      EXPECT_NEAR(kernel_.dW_dr(r, h), dr_fd, 1e-7 * dr_scale) << "r = " << r << ", h = " << h;
      EXPECT_NEAR(kernel_.dW_dh(r, h), dh_fd, 1e-7 * dh_scale) << "r = " << r << ", h = " << h;
    }
  }
}

template <int D>
void expect_gradient_is_dW_dr_along_r(const Kernel& k, double h, double scale) {
  using Vector = Eigen::Matrix<double, D, 1>;
  std::mt19937_64 rng(29);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 200; ++trial) {
    Vector r_vec;
    for (int i = 0; i < D; ++i) r_vec[i] = normal(rng) * 0.6 * k.support() * h;
    const double r = r_vec.norm();
    const Vector expected = r > 0.0 ? Vector(k.dW_dr(r, h) * r_vec / r) : Vector(Vector::Zero());
    EXPECT_LE((k.gradient<D>(r_vec, h) - expected).norm(), 1e-12 * scale);
  }
  EXPECT_TRUE((k.gradient<D>(Vector::Zero(), h).array() == 0.0).all());
}

TEST_P(KernelDerivatives, DensityTermsAndGradientAgreeWithW) {
  std::mt19937_64 rng(31);
  for (double h : {0.05, 1.0, 3.7}) {
    std::uniform_real_distribution<double> radius(0.0, 1.05 * kernel_.support() * h);
    const double W_scale = kernel_.W(0.0, h);
    const double dr_scale =
        max_abs_on_support(kernel_, [&](double q) { return kernel_.dW_dr(q * h, h); });
    const double dh_scale =
        max_abs_on_support(kernel_, [&](double q) { return kernel_.dW_dh(q * h, h); });
    for (int trial = 0; trial < 500; ++trial) {
      const double r = trial == 0 ? 0.0 : radius(rng);
      double W = 0.0, dW_dh = 0.0;
      kernel_.density_terms(r, 1.0 / h, W, dW_dh);
      EXPECT_NEAR(W, kernel_.W(r, h), 1e-12 * W_scale) << "r = " << r;
      EXPECT_NEAR(dW_dh, kernel_.dW_dh(r, h), 1e-12 * dh_scale) << "r = " << r;
      if (r > 0.0) {
        EXPECT_NEAR(kernel_.gradient_factor(r, 1.0 / h) * r, kernel_.dW_dr(r, h), 1e-12 * dr_scale);
      }
    }
    // dW/dh = -(D W + r dW/dr) / h, the identity the h-iteration relies on.
    for (int trial = 0; trial < 100; ++trial) {
      const double r = radius(rng);
      EXPECT_NEAR(kernel_.dW_dh(r, h), -(dim() * kernel_.W(r, h) + r * kernel_.dW_dr(r, h)) / h,
                  1e-12 * dh_scale);
    }
    switch (dim()) {
      case 1:
        expect_gradient_is_dW_dr_along_r<1>(kernel_, h, dr_scale);
        break;
      case 2:
        expect_gradient_is_dW_dr_along_r<2>(kernel_, h, dr_scale);
        break;
      default:
        expect_gradient_is_dW_dr_along_r<3>(kernel_, h, dr_scale);
        break;
    }
  }
}

// ---------------------------------------------------------------------------
// 9. Delta property on a uniform lattice.
//
// Particles sit on the unbounded lattice dx * Z^D (no boundaries, no periodic
// images: only the particles inside the support are visited) with V_b = dx^D;
// the estimate <f>(r_a) = sum_b f_b V_b W(r_a - r_b, h) is taken at fixed
// particles r_a (multiples of 1/8 in [1/4, 3/4]^D, on every level) and
// h = eta dx at fixed eta while dx is halved: dx = 1/16, 1/32, 1/64.
//
// The error has two parts: the smoothing error (sd h)^2 ∇²f / 2 + O(h^4),
// which is second order, and the lattice (partition-of-unity) error
// f (sum_b V_b W - 1), which depends on eta only and does not shrink with dx.
// At the usual eta = 1.2 the latter is 1-3 per cent for the Wendland kernels,
// so the raw estimate stops converging there; at eta = 2.5 it is below 4e-4
// for every kernel and the raw estimate shows its order over these levels.
// The normalised error <f> - f <1> removes the lattice error at lattice
// points (odd moments vanish by symmetry) and is tested at eta = 1.2.

double smooth_test_function(int d, double x, double y, double z) {
  double v = std::sin(2.0 * kPi * x);
  if (d > 1) v *= std::cos(2.0 * kPi * y);
  if (d > 2) v *= std::cos(2.0 * kPi * z);
  return 1.0 + 0.3 * v;
}

struct LatticeErrors {
  double raw = 0.0;         // max_a |<f>_a - f_a|
  double normalised = 0.0;  // max_a |<f>_a - f_a <1>_a|
  double unity = 0.0;       // max_a |<1>_a - 1|
};

LatticeErrors lattice_errors(const Kernel& k, double eta, int cells_per_unit) {
  const int d = k.dimension();
  const double dx = 1.0 / cells_per_unit, h = eta * dx, volume = std::pow(dx, d);
  const int reach = static_cast<int>(std::ceil(k.support() * eta));
  const int eighth = cells_per_unit / 8;
  LatticeErrors errors;
  int a[3] = {0, 0, 0};
  for (a[0] = 2; a[0] <= 6; ++a[0])
    for (a[1] = (d > 1 ? 2 : 0); a[1] <= (d > 1 ? 6 : 0); ++a[1])
      for (a[2] = (d > 2 ? 2 : 0); a[2] <= (d > 2 ? 6 : 0); ++a[2]) {
        const int centre[3] = {a[0] * eighth, a[1] * eighth, a[2] * eighth};
        double sum_f = 0.0, sum_one = 0.0;
        for (int i = -reach; i <= reach; ++i)
          for (int j = (d > 1 ? -reach : 0); j <= (d > 1 ? reach : 0); ++j)
            for (int l = (d > 2 ? -reach : 0); l <= (d > 2 ? reach : 0); ++l) {
              const double weight = volume * k.W(dx * std::sqrt(double(i * i + j * j + l * l)), h);
              if (weight == 0.0) continue;
              sum_one += weight;
              sum_f += weight * smooth_test_function(d, (centre[0] + i) * dx, (centre[1] + j) * dx,
                                                     (centre[2] + l) * dx);
            }
        const double f = smooth_test_function(d, centre[0] * dx, centre[1] * dx, centre[2] * dx);
        errors.raw = std::max(errors.raw, std::abs(sum_f - f));
        errors.normalised = std::max(errors.normalised, std::abs(sum_f - f * sum_one));
        errors.unity = std::max(errors.unity, std::abs(sum_one - 1.0));
      }
  return errors;
}

std::string format_orders(const std::vector<double>& orders) {
  std::string s;
  char buffer[32];
  for (double o : orders) {
    std::snprintf(buffer, sizeof buffer, "%s%.2f", s.empty() ? "" : " ", o);
    s += buffer;
  }
  return s;
}

TEST_P(KernelDeltaProperty, RawEstimateConvergesSecondOrderAtEta2p5) {
  const double eta = 2.5;
  std::vector<double> errors, orders;
  double unity = 0.0;
  for (int cells : {16, 32, 64}) {
    const auto e = lattice_errors(kernel_, eta, cells);
    errors.push_back(e.raw);
    unity = e.unity;
  }
  for (std::size_t i = 0; i + 1 < errors.size(); ++i)
    orders.push_back(std::log2(errors[i] / errors[i + 1]));
  RecordProperty("orders", format_orders(orders));
  std::cout << "[delta raw, eta=2.5] " << label() << ": errors " << errors[0] << ' ' << errors[1]
            << ' ' << errors[2] << ", orders " << format_orders(orders)
            << ", |sum V W - 1| = " << unity << '\n';
  for (double o : orders) EXPECT_GE(o, 1.5);
  EXPECT_LT(errors.back(), 0.02);
}

TEST_P(KernelDeltaProperty, NormalisedEstimateConvergesSecondOrderAtEta1p2) {
  const double eta = 1.2;
  std::vector<double> errors, raw, orders, raw_orders;
  double unity = 0.0;
  for (int cells : {16, 32, 64}) {
    const auto e = lattice_errors(kernel_, eta, cells);
    errors.push_back(e.normalised);
    raw.push_back(e.raw);
    unity = e.unity;
  }
  for (std::size_t i = 0; i + 1 < errors.size(); ++i) {
    orders.push_back(std::log2(errors[i] / errors[i + 1]));
    raw_orders.push_back(std::log2(raw[i] / raw[i + 1]));
  }
  RecordProperty("orders", format_orders(orders));
  RecordProperty("raw_orders_not_asserted", format_orders(raw_orders));
  std::cout << "[delta normalised, eta=1.2] " << label() << ": orders " << format_orders(orders)
            << " (raw, not asserted: " << format_orders(raw_orders) << "; |sum V W - 1| = " << unity
            << ")\n";
  for (double o : orders) EXPECT_GE(o, 1.5);
}

// ---------------------------------------------------------------------------
// 10. Known values.

TEST_P(KernelKnownValues, NormalisationMatchesPublishedValue) {
  // 1e-14 for the low-degree splines; the degree-8..11 Wendland expansions
  // lose digits to cancellation in the exact integration (about 1e-13).
  const double expected = published_sigma(GetParam().name, dim());
  const double tolerance =
      GetParam().name.starts_with("wendland_c") && GetParam().name != "wendland_c2" ? 5e-13 : 1e-14;
  EXPECT_NEAR(kernel_.normalisation(), expected, tolerance * expected);
}

TEST_P(KernelKnownValues, NeighbourNumberIsBallVolume) {
  for (double eta : {1.0, 1.2, 1.5}) {
    const double radius = kernel_.support() * eta;
    const double expected = dim() == 1   ? 2.0 * radius
                            : dim() == 2 ? kPi * radius * radius
                                         : 4.0 / 3.0 * kPi * radius * radius * radius;
    EXPECT_NEAR(kernel_.neighbour_number(eta), expected, 1e-13 * expected);
  }
}

TEST(KernelClosedForms, CubicSplineNormalisation) {
  const double expected[3] = {2.0 / 3.0, 10.0 / (7.0 * kPi), 1.0 / kPi};
  for (int d = 1; d <= 3; ++d)
    EXPECT_NEAR(Kernel::from_name("cubic_spline", d).normalisation(), expected[d - 1],
                1e-14 * expected[d - 1])
        << d << "D";
}

TEST(KernelClosedForms, CubicSpline3DNeighbourNumber) {
  const double n = Kernel::from_name("cubic_spline", 3).neighbour_number(1.2);
  EXPECT_NEAR(n, 4.0 / 3.0 * kPi * 2.4 * 2.4 * 2.4, 1e-12);
  EXPECT_NEAR(n, 57.906, 1e-3);
}

TEST(KernelClosedForms, SplineStandardDeviations1D) {
  // sigma * w for M_n (unit knot spacing) is the n-fold convolution of the unit
  // box, whose variance is 1/12: variance n/12 (1/3 for the cubic M4).
  EXPECT_NEAR(Kernel::from_name("cubic_spline", 1).standard_deviation(), std::sqrt(1.0 / 3.0),
              1e-14);
  EXPECT_NEAR(Kernel::from_name("quartic_spline", 1).standard_deviation(), std::sqrt(5.0 / 12.0),
              1e-14);
  EXPECT_NEAR(Kernel::from_name("quintic_spline", 1).standard_deviation(), std::sqrt(0.5), 1e-14);
}

TEST(KernelRegistry, SixNamedKernelsInEveryDimension) {
  const std::vector<std::string> expected{"cubic_spline", "quartic_spline", "quintic_spline",
                                          "wendland_c2",  "wendland_c4",    "wendland_c6"};
  EXPECT_EQ(Kernel::names(), expected);
  const double supports[6] = {2.0, 2.5, 3.0, 2.0, 2.0, 2.0};
  for (std::size_t i = 0; i < expected.size(); ++i)
    for (int d = 1; d <= 3; ++d)
      EXPECT_EQ(Kernel::from_name(expected[i], d).support(), supports[i]);
}

TEST(KernelRegistry, UnknownNameThrowsListingKnownKernels) {
  try {
    (void)Kernel::from_name("gaussian", 3);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("gaussian"), std::string::npos);
    for (const auto& name : Kernel::names())
      EXPECT_NE(message.find(name), std::string::npos) << message;
  }
}

TEST(KernelRegistry, BadDimensionThrows) {
  EXPECT_THROW((void)Kernel::from_name("cubic_spline", 0), std::invalid_argument);
  EXPECT_THROW((void)Kernel::from_name("wendland_c2", 4), std::invalid_argument);
}

// ---------------------------------------------------------------------------
// Strict behaviour near the support: pieces stored in powers of q would make
// w ~ (H - q)^n a sum of O(1) terms that cancel, so w and w' would come out as
// round-off noise of either sign (w < 0 from H - q ~ 0.03 for Wendland C6),
// and W(fl(H h), h) noise instead of 0. Pieces in powers of t = (right knot -
// q) keep w strictly positive and decreasing up to H.

TEST_P(KernelNearSupportRoundoff, StrictlyPositiveAndMonotoneUpToSupport) {
  const auto q = dense_samples(kernel_, 200000);
  int non_positive = 0, rises = 0, positive_slopes = 0;
  for (std::size_t i = 0; i < q.size(); ++i) {
    non_positive += !(kernel_.w(q[i]) > 0.0);
    positive_slopes += kernel_.dw_dq(q[i]) > 0.0;
    if (i + 1 < q.size()) rises += kernel_.w(q[i + 1]) > kernel_.w(q[i]);
  }
  EXPECT_EQ(non_positive, 0);
  EXPECT_EQ(rises, 0);
  EXPECT_EQ(positive_slopes, 0);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> log_h(-3.0, 3.0);
  int noisy = 0;
  for (int trial = 0; trial < 10000; ++trial) {
    const double h = std::pow(10.0, log_h(rng)), r = kernel_.support() * h;
    // Exact value here is at most ~ (ulp)^3 * w(0): zero to double precision.
    noisy += std::abs(kernel_.W(r, h)) > 1e-30 * kernel_.W(0.0, h);
    noisy += std::abs(kernel_.gradient_factor(r, 1.0 / h)) > 1e-30 * kernel_.W(0.0, h) / (h * h);
  }
  EXPECT_EQ(noisy, 0);
}

// The default eta's promise (kernel.hpp): on the generators' lattices (2D
// hexagonal, the shock tube's default, and bcc; 3D bcc), unstretched and
// stretched along x as a 1D compression or rarefaction does, the SPH density
// sum at a lattice point is within 0.1% (1D) or 0.3% (2D/3D) of the true
// density. A density bias beyond that does not shrink with N and shows in
// every shock-tube plateau.
template <int D>
double lattice_density_bias(const Kernel& kernel, double eta, double stretch,
                            sph::Lattice lattice = sph::Lattice::bcc) {
  const int cells =
      2 * static_cast<int>(std::ceil(kernel.support() * eta * 2.0 / std::min(1.0, stretch))) + 3;
  Eigen::Matrix<double, D, 1> lower = -0.5 * cells * sph::lattice_cell_aspect<D>(lattice);
  Eigen::Matrix<double, D, 1> upper = -lower;
  lower[0] *= stretch;
  upper[0] *= stretch;
  const auto points =
      sph::crystal_lattice<D>(lattice, lower, upper, Eigen::Matrix<int, D, 1>::Constant(cells));
  const double volume = (upper - lower).prod() / static_cast<double>(points.cols());
  const double h = eta * std::pow(volume, 1.0 / D);
  Eigen::Index centre = 0;  // the point nearest the middle of the block
  for (Eigen::Index i = 1; i < points.cols(); ++i)
    if (points.col(i).norm() < points.col(centre).norm()) centre = i;
  double rho = 0.0;
  for (Eigen::Index i = 0; i < points.cols(); ++i)
    rho += volume * kernel.W((points.col(i) - points.col(centre)).norm(), h);
  return rho - 1.0;
}

TEST_P(KernelDefaultEta, LatticeDensityWithinItsStatedBias) {
  const double eta = Kernel::default_eta(GetParam().name, dim());
  const double bound = dim() == 1 ? 1e-3 : 3e-3;
  double worst = 0.0;
  for (double stretch : {0.5, 0.7, 1.0, 1.4, 2.0, 2.4}) {
    std::vector<double> biases;
    if (dim() == 1) biases = {lattice_density_bias<1>(kernel_, eta, stretch)};
    if (dim() == 2)
      biases = {lattice_density_bias<2>(kernel_, eta, stretch, sph::Lattice::close_packed),
                lattice_density_bias<2>(kernel_, eta, stretch, sph::Lattice::bcc)};
    if (dim() == 3) biases = {lattice_density_bias<3>(kernel_, eta, stretch)};
    for (std::size_t k = 0; k < biases.size(); ++k) {
      worst = std::max(worst, std::abs(biases[k]));
      EXPECT_LT(std::abs(biases[k]), bound)
          << "stretch " << stretch << ", eta " << eta << (k == 0 ? "" : ", 2D bcc");
    }
  }
  std::printf("[default eta] %s: eta %.2f, worst lattice density bias %.3f%%\n", label().c_str(),
              eta, 100.0 * worst);
}

TEST(KernelOldDefaultEta, TheCubicSplineAtEta12IsBiasedBeyondTheBound) {
  // The case that motivated the table: the old default, 1.2 everywhere.
  const Kernel cubic1 = Kernel::from_name("cubic_spline", 1),
               cubic3 = Kernel::from_name("cubic_spline", 3);
  EXPECT_GT(std::abs(lattice_density_bias<1>(cubic1, 1.2, 1.0)), 1e-3);
  EXPECT_GT(std::abs(lattice_density_bias<3>(cubic3, 1.2, 1.0)), 3e-3);
}

TEST(KernelOldDefaultEta, TheWendlandKernelsAtTheirBccEtaAreBiasedOnTheHexagonalLattice) {
  // 2D defaults chosen on bcc alone (C2 1.8, C4 1.6, C6 1.7) miss the bound
  // on the hexagonal lattice the 2D shock tube now uses.
  const std::pair<const char*, double> old_2d[] = {
      {"wendland_c2", 1.8}, {"wendland_c4", 1.6}, {"wendland_c6", 1.7}};
  for (const auto& [name, eta] : old_2d) {
    double worst = 0.0;
    for (double stretch : {0.5, 0.7, 1.0, 1.4, 2.0, 2.4})
      worst =
          std::max(worst, std::abs(lattice_density_bias<2>(Kernel::from_name(name, 2), eta, stretch,
                                                           sph::Lattice::close_packed)));
    EXPECT_GT(worst, 3e-3) << name;
  }
}

}  // namespace
