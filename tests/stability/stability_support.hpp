// Shared by the stability tests: run a named scene at a test resolution in a
// temporary folder, inspect its final snapshot (finite fields, positive
// density, pressure and internal energy), and print and record the figures
// that the suite's table reports.
#pragma once

#include <gtest/gtest.h>

#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "../support/scene_runner.hpp"
#include "sph/snapshot.hpp"

namespace sph::stability {

using testing_support::metric;

struct FinalState {
  std::size_t particles = 0;
  bool finite = true;
  double min_density = 0, min_pressure = 0, min_internal_energy = 0;
  double max_smoothing_length = 0;
};

template <int D>
FinalState inspect(const Particles<D>& p) {
  FinalState f;
  f.particles = static_cast<std::size_t>(p.size());
  f.finite = p.position.allFinite() && p.velocity.allFinite() && p.internal_energy.allFinite() &&
             p.density.allFinite() && p.pressure.allFinite() && p.smoothing_length.allFinite();
  f.min_density = p.density.minCoeff();
  f.min_pressure = p.pressure.minCoeff();
  f.min_internal_energy = p.internal_energy.minCoeff();
  f.max_smoothing_length = p.smoothing_length.maxCoeff();
  return f;
}

inline FinalState inspect_snapshot(const std::filesystem::path& path) {
  switch (snapshot_dimension(path)) {
    case 1:
      return inspect(read_snapshot<1>(path).particles);
    case 2:
      return inspect(read_snapshot<2>(path).particles);
    default:
      return inspect(read_snapshot<3>(path).particles);
  }
}

struct CaseResult {
  Scene scene;
  RunResult run;
  FinalState final_state;
  std::shared_ptr<testing_support::TempFolder> folder;  // keeps the snapshots until the end
  const std::filesystem::path& final_snapshot() const { return run.snapshots.back(); }
};

// Runs `scene` with snapshots only at the start and the end (unless the
// overrides say otherwise).
inline CaseResult run_case(const std::string& scene_name, std::vector<std::string> overrides,
                           const std::string& tag) {
  overrides.insert(overrides.begin(), "output.every=0");
  CaseResult c{testing_support::named_scene(scene_name, overrides),
               {},
               {},
               std::make_shared<testing_support::TempFolder>("stability_" + tag)};
  c.run = testing_support::run_in(c.scene, c.folder->path());
  c.final_state = inspect_snapshot(c.final_snapshot());
  return c;
}

// What every case must show, whatever its accuracy: it reached its end time
// (run_scene throws StateError on NaN, rho <= 0, u < 0 or a step collapse),
// and the final state is finite with rho, u and P strictly positive.
inline void expect_physical(const CaseResult& c) {
  EXPECT_DOUBLE_EQ(c.run.end_time, c.scene.t_end);
  EXPECT_TRUE(c.final_state.finite);
  EXPECT_GT(c.final_state.min_density, 0.0);
  EXPECT_GT(c.final_state.min_internal_energy, 0.0);
  EXPECT_GT(c.final_state.min_pressure, 0.0);
}

// One line of the suite's table, and the same figures as test properties.
inline void report(const std::string& tag, const CaseResult& c,
                   const std::vector<std::string>& metrics,
                   const std::vector<std::pair<std::string, double>>& extra = {}) {
  std::ostringstream line;
  line << std::setprecision(3) << "[stability] " << tag << ": N " << c.run.particles << ", steps "
       << c.run.steps << ", wall " << c.run.wall_seconds << " s, energy " << c.run.energy_error
       << ", momentum " << c.run.momentum_error << ", min rho " << c.final_state.min_density
       << ", min u " << c.final_state.min_internal_energy;
  auto property = [&](const std::string& name, double value) {
    std::ostringstream v;
    v << std::setprecision(6) << value;
    ::testing::Test::RecordProperty(tag + "." + name, v.str());
  };
  auto record = [&](const std::string& name, double value) {
    line << ", " << name << " " << value;
    property(name, value);
  };
  property("steps", static_cast<double>(c.run.steps));
  property("wall_seconds", c.run.wall_seconds);
  property("energy_error", c.run.energy_error);
  property("momentum_error", c.run.momentum_error);
  for (const auto& name : metrics) record(name, metric(c.run, name));
  for (const auto& [name, value] : extra) record(name, value);
  std::cout << line.str() << "\n";
}

}  // namespace sph::stability
