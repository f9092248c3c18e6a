#include "sph/kernel.hpp"

#include <algorithm>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace sph {

double Polynomial::operator()(double q) const {
  double sum = 0.0;
  for (auto it = coefficients.rbegin(); it != coefficients.rend(); ++it) sum = sum * q + *it;
  return sum;
}

Polynomial Polynomial::derivative() const {
  Polynomial d;
  for (std::size_t k = 1; k < coefficients.size(); ++k)
    d.coefficients.push_back(static_cast<double>(k) * coefficients[k]);
  if (d.coefficients.empty()) d.coefficients.push_back(0.0);
  return d;
}

double Polynomial::integral_times_power(int power, double a, double b) const {
  double sum = 0.0;
  for (std::size_t k = 0; k < coefficients.size(); ++k) {
    const int n = static_cast<int>(k) + power + 1;
    sum += coefficients[k] * (std::pow(b, n) - std::pow(a, n)) / n;
  }
  return sum;
}

Polynomial Polynomial::operator*(const Polynomial& other) const {
  Polynomial p;
  p.coefficients.assign(coefficients.size() + other.coefficients.size() - 1, 0.0);
  for (std::size_t i = 0; i < coefficients.size(); ++i)
    for (std::size_t j = 0; j < other.coefficients.size(); ++j)
      p.coefficients[i + j] += coefficients[i] * other.coefficients[j];
  return p;
}

Polynomial Polynomial::operator+(const Polynomial& other) const {
  Polynomial p;
  p.coefficients.assign(std::max(coefficients.size(), other.coefficients.size()), 0.0);
  for (std::size_t i = 0; i < coefficients.size(); ++i) p.coefficients[i] += coefficients[i];
  for (std::size_t i = 0; i < other.coefficients.size(); ++i)
    p.coefficients[i] += other.coefficients[i];
  return p;
}

Polynomial Polynomial::scaled(double factor) const {
  Polynomial p = *this;
  for (double& c : p.coefficients) c *= factor;
  return p;
}

Polynomial Polynomial::power(int exponent) const {
  Polynomial p{{1.0}};
  for (int k = 0; k < exponent; ++k) p = p * *this;
  return p;
}

Polynomial Polynomial::composed_linear(double offset, double slope) const {
  const Polynomial inner{{offset, slope}};
  Polynomial result{{0.0}};
  for (std::size_t k = 0; k < coefficients.size(); ++k)
    result = result + inner.power(static_cast<int>(k)).scaled(coefficients[k]);
  return result;
}

namespace {

// Surface of the unit sphere in D dimensions: the factor of the seed's rule.
double unit_sphere_surface(int dimension) {
  switch (dimension) {
    case 1:
      return 2.0;
    case 2:
      return 2.0 * std::numbers::pi;
    default:
      return 4.0 * std::numbers::pi;
  }
}

double unit_ball_volume(int dimension) {
  return unit_sphere_surface(dimension) / dimension;
}

// A B-spline written as a sum of truncated powers  coef * (centre - q)^n,
// each active only where centre > q (the M4/M5/M6 definitions).
struct TruncatedPower {
  double coefficient;
  double centre;
};

Kernel b_spline(std::string name, int dimension, int exponent,
                const std::vector<TruncatedPower>& terms) {
  std::vector<double> knots{0.0};
  for (auto it = terms.rbegin(); it != terms.rend(); ++it) knots.push_back(it->centre);
  std::sort(knots.begin(), knots.end());
  std::vector<Polynomial> pieces;
  for (std::size_t k = 0; k + 1 < knots.size(); ++k) {
    Polynomial piece{{0.0}};
    for (const auto& term : terms) {
      if (term.centre >= knots[k + 1]) {
        // centre - q = (centre - right knot) + t, t = right knot - q
        const Polynomial bracket{{term.centre - knots[k + 1], 1.0}};
        piece = piece + bracket.power(exponent).scaled(term.coefficient);
      }
    }
    pieces.push_back(piece);
  }
  return Kernel(std::move(name), dimension, std::move(knots), std::move(pieces));
}

// Wendland function psi(x) = (1-x)^n * p(x) on [0, 1), used as w(q) = psi(q/2).
Kernel wendland(std::string name, int dimension, int exponent, const Polynomial& factor) {
  // x = q/2 = 1 - t/2, so (1 - x)^n = (t/2)^n exactly.
  const Polynomial half_t{{0.0, 0.5}};
  return Kernel(std::move(name), dimension, {0.0, 2.0},
                {half_t.power(exponent) * factor.composed_linear(1.0, -0.5)});
}

}  // namespace

Kernel::Kernel(std::string name, int dimension, std::vector<double> knots,
               std::vector<Polynomial> pieces)
    : name_(std::move(name)), dimension_(dimension), knots_(std::move(knots)) {
  if (dimension < 1 || dimension > 3)
    throw std::invalid_argument("kernel dimension must be 1, 2 or 3");
  if (pieces.empty() || pieces.size() + 1 != knots_.size() ||
      static_cast<int>(pieces.size()) > kMaxPieces)
    throw std::invalid_argument("kernel " + name_ + ": pieces and knots do not match");
  support_ = knots_.back();
  auto to_coefficients = [&](const Polynomial& p) {
    if (static_cast<int>(p.coefficients.size()) > kMaxCoefficients)
      throw std::invalid_argument("kernel " + name_ + ": degree too high");
    Coefficients c{};
    std::copy(p.coefficients.begin(), p.coefficients.end(), c.begin());
    degree_ = std::max(degree_, static_cast<int>(p.coefficients.size()) - 1);
    return c;
  };
  double integral = 0.0, second_moment = 0.0;
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    // Pieces are polynomials in t = knots[k+1] - q; dq = -dt.
    const Polynomial dp = pieces[k].derivative();
    w_.push_back(to_coefficients(pieces[k]));
    dw_.push_back(to_coefficients(dp.scaled(-1.0)));
    d2w_.push_back(to_coefficients(dp.derivative()));
    const double right = knots_[k + 1], width = right - knots_[k];
    const Polynomial q_of_t{{right, -1.0}};
    integral += (pieces[k] * q_of_t.power(dimension - 1)).integral_times_power(0, 0.0, width);
    second_moment += (pieces[k] * q_of_t.power(dimension + 1)).integral_times_power(0, 0.0, width);
  }
  // The zero piece beyond H, and the tables of the branch-free lookup.
  w_.push_back(Coefficients{});
  dw_.push_back(Coefficients{});
  d2w_.push_back(Coefficients{});
  const int count = static_cast<int>(pieces.size());
  for (int k = 0; k < kMaxPieces; ++k)
    piece_start_[k] = k < count ? knots_[k + 1] : std::numeric_limits<double>::infinity();
  for (int k = 0; k <= kMaxPieces; ++k) piece_end_[k] = k < count ? knots_[k + 1] : support_;
  // The seed's rule, term by term: 1/sigma = S_D ∫ w q^(D-1) dq.
  sigma_ = 1.0 / (unit_sphere_surface(dimension) * integral);
  // Per-axis variance: (1/D) ∫ |q|² W d^Dq.
  std_dev_ = std::sqrt(sigma_ * unit_sphere_surface(dimension) * second_moment / dimension);
}

double Kernel::evaluate_left(double q, const std::vector<Coefficients>& pieces) const {
  if (q <= 0.0 || q > support_) return 0.0;
  int piece = 0;
  while (q > knots_[piece + 1]) ++piece;
  return horner(pieces[piece], knots_[piece + 1] - q);
}

namespace {

// One piece on [lo, hi), Horner in t = hi - q at a fixed degree: one loop
// over the lanes, which the compiler vectorises.
template <int Degree>
void select_piece(const double* c, double lo, double hi, const double* q, double* out, int n) {
#pragma omp simd
  for (int s = 0; s < n; ++s) {
    const double t = hi - q[s];
    double sum = c[Degree];
    for (int k = Degree - 1; k >= 0; --k) sum = sum * t + c[k];
    out[s] = (q[s] >= lo && q[s] < hi) ? sum : out[s];
  }
}

template <int... Degrees>
void select_piece_of_degree(int degree, std::integer_sequence<int, Degrees...>, const double* c,
                            double lo, double hi, const double* q, double* out, int n) {
  ((degree == Degrees ? select_piece<Degrees>(c, lo, hi, q, out, n) : void()), ...);
}

}  // namespace

void Kernel::evaluate_batch(const std::vector<Coefficients>& pieces, const double* q, double* out,
                            int n) const {
#pragma omp simd
  for (int s = 0; s < n; ++s) out[s] = 0.0;  // q >= H, and the zero piece
  const int count = static_cast<int>(knots_.size()) - 1;
  for (int piece = 0; piece < count; ++piece)
    select_piece_of_degree(degree_, std::make_integer_sequence<int, kMaxCoefficients>{},
                           pieces[piece].data(), piece == 0 ? 0.0 : knots_[piece],
                           knots_[piece + 1], q, out, n);
}

double Kernel::neighbour_number(double eta) const {
  return unit_ball_volume(dimension_) * std::pow(support_ * eta, dimension_);
}

const std::vector<std::string>& Kernel::names() {
  static const std::vector<std::string> known{"cubic_spline", "quartic_spline", "quintic_spline",
                                              "wendland_c2",  "wendland_c4",    "wendland_c6"};
  return known;
}

double Kernel::default_eta(std::string_view name, int dimension) {
  struct Entry {
    const char* name;
    double eta[3];  // 1D, 2D, 3D
  };
  static constexpr Entry table[] = {
      {"cubic_spline", {1.05, 1.2, 1.28}},  {"quartic_spline", {1.0, 1.2, 1.25}},
      {"quintic_spline", {1.05, 1.0, 1.0}}, {"wendland_c2", {1.7, 1.9, 1.6}},
      {"wendland_c4", {1.5, 1.8, 1.65}},    {"wendland_c6", {1.6, 1.85, 1.65}},
  };
  for (const Entry& e : table)
    if (name == e.name && dimension >= 1 && dimension <= 3) return e.eta[dimension - 1];
  from_name(name, dimension);  // throws, naming the known kernels
  throw std::invalid_argument("no default eta for dimension " + std::to_string(dimension));
}

// The registry of kernels: each entry is data (its pieces), not code.
Kernel Kernel::from_name(std::string_view name, int dimension) {
  if (name == "cubic_spline")  // M4, H = 2
    return b_spline("cubic_spline", dimension, 3, {{0.25, 2.0}, {-1.0, 1.0}});
  if (name == "quartic_spline")  // M5, H = 2.5
    return b_spline("quartic_spline", dimension, 4, {{1.0, 2.5}, {-5.0, 1.5}, {10.0, 0.5}});
  if (name == "quintic_spline")  // M6, H = 3
    return b_spline("quintic_spline", dimension, 5, {{1.0, 3.0}, {-6.0, 2.0}, {15.0, 1.0}});
  // Wendland (1995) functions; the 1D ones differ from the 2D/3D ones.
  const bool one_d = dimension == 1;
  if (name == "wendland_c2")
    return one_d ? wendland("wendland_c2", dimension, 3, Polynomial{{1.0, 3.0}})
                 : wendland("wendland_c2", dimension, 4, Polynomial{{1.0, 4.0}});
  if (name == "wendland_c4")
    return one_d ? wendland("wendland_c4", dimension, 5, Polynomial{{1.0, 5.0, 8.0}})
                 : wendland("wendland_c4", dimension, 6, Polynomial{{1.0, 6.0, 35.0 / 3.0}});
  if (name == "wendland_c6")
    return one_d ? wendland("wendland_c6", dimension, 7, Polynomial{{1.0, 7.0, 19.0, 21.0}})
                 : wendland("wendland_c6", dimension, 8, Polynomial{{1.0, 8.0, 25.0, 32.0}});
  std::ostringstream message;
  message << "unknown kernel '" << name << "'; known kernels:";
  for (const auto& known : names()) message << ' ' << known;
  throw std::invalid_argument(message.str());
}

}  // namespace sph
