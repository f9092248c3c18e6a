// A travelling sound wave of small amplitude in a periodic box: the smooth
// problem with a known (linear) solution, used to check integrator order,
// time reversibility and agreement between integrators.
//   rho = rho0 (1 + A sin(k(x - c t))),  v_x = c A sin(k(x - c t)),
// with P and u following adiabatically (or isothermally). Errors of order A²
// come from the nonlinearity, so compare at A well below the target error.
#include <cmath>
#include <numbers>
#include <sstream>

#include "sph/eos.hpp"
#include "sph/problems.hpp"
#include "sph/scene.hpp"

namespace sph {

namespace {

struct SoundWave {
  static constexpr const char* name = "sound_wave";
  static constexpr const char* description = "linear sound wave in a periodic box (smooth, exact)";

  static Schema keys() {
    return {
        positive_key("problem.density", 1.0, "background density rho0"),
        positive_key("problem.pressure", 0.6, "background pressure (ideal gas)"),
        positive_key("problem.amplitude", 1e-4, "relative density amplitude A"),
        integer_key("problem.wavelengths", 1, "wavelengths across the unit box", 1, 1000),
    };
  }

  static double particle_estimate(const Scene& s) {
    return lattice_points(s.resolution, s.dimension);
  }

  // The wave's parameters, read once for set-up, comparison and profile.
  struct Wave {
    double rho0, P0, amplitude, k, c;
    explicit Wave(const Scene& s)
        : rho0(s.config.real("problem.density")),
          P0(s.config.real("problem.pressure")),
          amplitude(s.config.real("problem.amplitude")),
          k(2.0 * std::numbers::pi * static_cast<double>(s.config.integer("problem.wavelengths"))),
          c(s.eos.kind == EquationOfState::Kind::isothermal ? s.eos.sound_speed
                                                            : std::sqrt(s.eos.gamma * P0 / rho0)) {}
    double phase(double x, double t) const { return std::sin(k * (x - c * t)); }
  };

  template <int D>
  static InitialState<D> generate(const Scene& s) {
    const Wave wave(s);
    const double rho0 = wave.rho0, P0 = wave.P0, A = wave.amplitude, k = wave.k, c = wave.c;
    const long per_axis = std::lround(s.resolution);
    if (std::abs(per_axis - s.resolution) > 1e-9 || per_axis < 4)
      throw ConfigError(s.source +
                        ": problem.resolution must be a whole number >= 4 for the unit box");
    InitialState<D> out;
    out.domain.lower.setZero();
    out.domain.upper.setOnes();
    Eigen::Matrix<int, D, 1> counts;
    counts.setConstant(static_cast<int>(per_axis));
    const VecArray<D> lattice = regular_lattice<D>(out.domain.lower, out.domain.upper, counts);
    const EquationOfState eos = s.eos;
    Particles<D>& p = out.particles;
    p.resize(lattice.cols());
    const double mass = rho0 / static_cast<double>(lattice.cols());
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      // Displace the lattice so the density follows 1 + A sin(kx):
      // x = x0 + A cos(k x0) / k gives rho = rho0 / (1 - A sin(k x0)) to first order.
      const double x0 = lattice(0, i);
      p.position.col(i) = lattice.col(i);
      p.position(0, i) = x0 + A * std::cos(k * x0) / k;
      out.domain.wrap(p.position.col(i));
      const double phase = std::sin(k * p.position(0, i));
      const double rho = rho0 * (1.0 + A * phase);
      p.velocity(0, i) = c * A * phase;
      const double P = s.eos.kind == EquationOfState::Kind::isothermal
                           ? c * c * rho
                           : P0 * std::pow(rho / rho0, s.eos.gamma);
      p.internal_energy[i] = eos.internal_energy(rho, P);
      p.mass[i] = mass;
      p.id[i] = i;
      p.smoothing_length[i] = s.eta / s.resolution;
    }
    return out;
  }

  template <int D>
  static Comparison compare(const Scene& s, const Particles<D>& p, const Domain<D>&, double time) {
    const Wave wave(s);
    const double rho0 = wave.rho0, A = wave.amplitude, c = wave.c;
    double err_rho = 0, err_v = 0;
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      const double phase = wave.phase(p.position(0, i), time);
      err_rho += std::abs(p.density[i] - rho0 * (1.0 + A * phase));
      err_v += std::abs(p.velocity(0, i) - c * A * phase);
    }
    const double n = static_cast<double>(std::max<Eigen::Index>(p.size(), 1));
    Comparison out;
    out.region = "the whole periodic box";
    out.metrics.push_back({"L1_density", err_rho / n, "mean |rho - exact linear wave|"});
    out.metrics.push_back({"L1_velocity", err_v / n, "mean |v_x - exact linear wave|"});
    out.metrics.push_back({"L1_velocity_relative", err_v / n / (c * A * 2.0 / std::numbers::pi),
                           "L1_velocity / mean |exact v_x|"});
    return out;
  }

  static ExactProfile profile(const Scene& s, double time, int samples) {
    const Wave wave(s);
    ExactProfile out{"x", {"density", "velocity"}, {}};
    for (int j = 0; j < samples; ++j) {
      const double x = (j + 0.5) / samples;
      const double phase = wave.phase(x, time);
      out.rows.push_back(
          {x, wave.rho0 * (1.0 + wave.amplitude * phase), wave.c * wave.amplitude * phase});
    }
    return out;
  }
};

// A uniform gas at rest in a periodic box (optionally jittered): the state
// that must stay at rest, and the set-up of the pairing-instability check.
struct UniformBox {
  static constexpr const char* name = "uniform_box";
  static constexpr const char* description = "uniform gas in a periodic unit box";

  static Schema keys() {
    return {positive_key("problem.density", 1.0, "density"),
            positive_key("problem.pressure", 1.0, "pressure")};
  }

  static double particle_estimate(const Scene& s) {
    return lattice_points(s.resolution, s.dimension);
  }

  template <int D>
  static InitialState<D> generate(const Scene& s) {
    const long per_axis = std::lround(s.resolution);
    if (std::abs(per_axis - s.resolution) > 1e-9 || per_axis < 2)
      throw ConfigError(s.source +
                        ": problem.resolution must be a whole number >= 2 for the unit box");
    InitialState<D> out;
    out.domain.lower.setZero();
    out.domain.upper.setOnes();
    Eigen::Matrix<int, D, 1> counts;
    counts.setConstant(static_cast<int>(per_axis));
    const EquationOfState eos = s.eos;
    const double rho = s.config.real("problem.density");
    Particles<D>& p = out.particles;
    const VecArray<D> lattice = regular_lattice<D>(out.domain.lower, out.domain.upper, counts);
    p.resize(lattice.cols());
    p.position = lattice;
    p.mass.setConstant(rho / static_cast<double>(p.size()));
    p.internal_energy.setConstant(eos.internal_energy(rho, s.config.real("problem.pressure")));
    for (Eigen::Index i = 0; i < p.size(); ++i) p.id[i] = i;
    p.smoothing_length.setConstant(s.eta / s.resolution);
    jitter_positions(p, out.domain, s.jitter, 1.0 / s.resolution, s.seed);
    return out;
  }
};

}  // namespace

ProblemGenerator sound_wave_generator() {
  return make_generator<SoundWave>();
}
ProblemGenerator uniform_box_generator() {
  return make_generator<UniformBox>();
}

}  // namespace sph
