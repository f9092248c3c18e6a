// Smoothing kernels: W(r, h) = sigma / h^D * w(r / h), supported on r < H h.
//
// Convention, stated once for the whole code: `h` is the smoothing length and
// H·h the compact support radius (H = 2 for the cubic M4 spline, as in
// shared/seeds/on-smoothing-kernels.md). Snapshots store this h.
//
// Every kernel here is a piecewise polynomial in q = r/h, so a kernel is data:
// its pieces' coefficients, stored in powers of t = (right knot - q) so that
// w ~ t^n near the support stays accurate instead of cancelling. dw/dq and d2w/dq2 are derived from
// them, and the normalisation sigma is integrated exactly from the seed's rule
//   1/sigma = 2∫w dq (1D), 2π∫w q dq (2D), 4π∫w q² dq (3D).
// A Kernel is built for one dimension (the Wendland shapes differ in 1D).
// It has no virtual calls: the pair loops take it by const reference and
// evaluate it with a short Horner loop.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

namespace sph {

// A polynomial in q, coefficients in increasing powers.
struct Polynomial {
  std::vector<double> coefficients;

  double operator()(double q) const;
  Polynomial derivative() const;
  // Exact integral of q^power * p(q) over [a, b].
  double integral_times_power(int power, double a, double b) const;
  Polynomial operator*(const Polynomial& other) const;
  Polynomial operator+(const Polynomial& other) const;
  Polynomial scaled(double factor) const;
  // p(offset + slope * q)
  Polynomial composed_linear(double offset, double slope) const;
  Polynomial power(int exponent) const;
};

class Kernel {
 public:
  // Largest number of coefficients of any piece (Wendland C6: degree 11).
  static constexpr int kMaxCoefficients = 12;
  static constexpr int kMaxPieces = 3;

  // Pieces on consecutive intervals [knots[k], knots[k+1]) with knots[0] = 0
  // and the last knot the support H; piece k is a polynomial in
  // t = knots[k+1] - q.
  Kernel(std::string name, int dimension, std::vector<double> knots,
         std::vector<Polynomial> pieces);

  // Throws std::invalid_argument naming the known kernels.
  static Kernel from_name(std::string_view name, int dimension);
  static const std::vector<std::string>& names();
  // The eta a scene gets when it names none: for each kernel and dimension,
  // the smallest eta at or above Phantom's hfact whose SPH density on the
  // lattices our generators use (1D uniform; 2D hexagonal and bcc, 3D bcc,
  // each also stretched 0.5-2.4x along x, as a 1D wave does) is within 0.1% (1D) or
  // 0.3% (2D/3D) of the true density. At eta = 1 the B-splines are a
  // partition of unity on a 1D lattice (exact), but the cubic's and quintic's
  // neighbours then sit on their knots, where w''' jumps: the right-hand side
  // loses smoothness in time (Dormand-Prince drops to 4th order), so they
  // take 1.05 (bias 0.01%). The cubic spline at eta 1.2 misses by 0.18% in
  // 1D and 0.49% on a 3D bcc lattice: an error that does not shrink with N.
  // tests/unit/test_kernel.cpp measures every entry (KernelDefaultEta).
  static double default_eta(std::string_view name, int dimension);

  const std::string& name() const { return name_; }
  int dimension() const { return dimension_; }
  double support() const { return support_; }
  double normalisation() const { return sigma_; }
  // Standard deviation of W per axis, in units of h: kernels are compared at
  // equal resolution through this, not at equal h (Dehnen & Aly 2012).
  double standard_deviation() const { return std_dev_; }
  // Expected neighbours inside H h when h = eta (m / rho)^(1/D).
  double neighbour_number(double eta) const;
  const std::vector<double>& knots() const { return knots_; }

  // Dimensionless shape and its derivatives; zero for q >= H.
  double w(double q) const { return evaluate(q, w_); }
  double dw_dq(double q) const { return evaluate(q, dw_); }
  double d2w_dq2(double q) const { return evaluate(q, d2w_); }
  // Left limit at q (approaching from below), for continuity checks.
  double w_left(double q) const { return evaluate_left(q, w_); }
  double dw_dq_left(double q) const { return evaluate_left(q, dw_); }
  double d2w_dq2_left(double q) const { return evaluate_left(q, d2w_); }

  double W(double r, double h) const { return sigma_ / pow_dim(h) * w(r / h); }
  double dW_dr(double r, double h) const { return sigma_ / (pow_dim(h) * h) * dw_dq(r / h); }
  // ∂W/∂h at fixed r: -sigma/h^(D+1) (D w + q w').
  double dW_dh(double r, double h) const {
    const double q = r / h;
    return -sigma_ / (pow_dim(h) * h) * (dimension_ * w(q) + q * dw_dq(q));
  }

  // What the density loop needs, from one piece lookup: W and dW/dh.
  void density_terms(double r, double h_inv, double& W_out, double& dW_dh_out) const {
    const double q = r * h_inv;
    const double norm = sigma_ * pow_dim(h_inv);
    const int piece = piece_of(q);
    const double t = piece_end_[piece] - q;
    const double wq = horner(w_[piece], t);
    const double dwq = horner(dw_[piece], t);
    W_out = norm * wq;
    dW_dh_out = -norm * h_inv * (dimension_ * wq + q * dwq);
  }

  // dW/dr / r, the factor that turns a separation vector into ∇W; finite at r = 0.
  double gradient_factor(double r, double h_inv) const {
    const double q = r * h_inv;
    if (r == 0.0) return 0.0;
    const int piece = piece_of(q);
    return sigma_ * pow_dim(h_inv) * h_inv * horner(dw_[piece], piece_end_[piece] - q) / r;
  }

  // Batch forms for the pair loops, over n <= kBatch values of q >= 0:
  // w[s] = w(q[s]) and dw[s] = dw/dq(q[s]), the same values as w() and
  // dw_dq() bit for bit, in loops the compiler vectorises: every piece is
  // evaluated for every q and the one q falls in is kept (a select, where a
  // table lookup per lane would be a gather).
  static constexpr int kBatch = 64;
  void w_batch(const double* q, double* w, int n) const { evaluate_batch(w_, q, w, n); }
  void dw_dq_batch(const double* q, double* dw, int n) const { evaluate_batch(dw_, q, dw, n); }

  template <int D>
  Eigen::Matrix<double, D, 1> gradient(const Eigen::Matrix<double, D, 1>& r_ab, double h) const {
    return gradient_factor(r_ab.norm(), 1.0 / h) * r_ab;
  }

 private:
  using Coefficients = std::array<double, kMaxCoefficients>;

  // Horner over this kernel's own degree: the bound is fixed for a whole loop.
  double horner(const Coefficients& c, double q) const {
    double sum = c[degree_];
    for (int k = degree_ - 1; k >= 0; --k) sum = sum * q + c[k];
    return sum;
  }
  // Which piece q (>= 0) falls in, without a branch: neighbours fall on
  // either side of a knot at random, so a branch would mispredict about half
  // the time. q >= H gives the all-zero piece after the last one.
  int piece_of(double q) const {
    int piece = 0;
    for (int k = 0; k < kMaxPieces; ++k) piece += q >= piece_start_[k];
    return piece;
  }
  // Inline: the pair loops call this twice per pair.
  double evaluate(double q, const std::vector<Coefficients>& pieces) const {
    if (q < 0.0) return 0.0;
    const int piece = piece_of(q);
    return horner(pieces[piece], piece_end_[piece] - q);
  }
  double evaluate_left(double q, const std::vector<Coefficients>& pieces) const;
  void evaluate_batch(const std::vector<Coefficients>& pieces, const double* q, double* out,
                      int n) const;
  double pow_dim(double h) const {
    return dimension_ == 1 ? h : (dimension_ == 2 ? h * h : h * h * h);
  }

  std::string name_;
  int dimension_;
  int degree_ = 0;
  double support_;
  double sigma_;
  double std_dev_;
  std::vector<double> knots_;
  // For the branch-free lookup: piece k+1 starts at piece_start_[k] (+inf
  // past the last piece; the support H starts the zero piece), and piece k
  // ends at piece_end_[k]. The coefficient tables carry the zero piece last.
  std::array<double, kMaxPieces> piece_start_{};
  std::array<double, kMaxPieces + 1> piece_end_{};
  std::vector<Coefficients> w_, dw_, d2w_;
};

}  // namespace sph
