// What a run tells the person watching it, on a terminal or in a batch log:
// a banner at the start (scene, N, dimension, kernel, integrator, effects,
// threads, version), one line per snapshot, and off a terminal a heartbeat
// line at least every `heartbeat_seconds`; on a terminal an in-place progress
// line as well. The remaining time comes from the rate at which simulated
// time has advanced recently, not since the start: a Sedov blast's step grows
// as the shock slows, and the average rate overstated its ETA fourfold.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <string>
#include <utility>

#include "sph/scene.hpp"

namespace sph {

// Remaining wall time from the simulated time gained over a recent window
// of wall time (a fifth of the elapsed time, between 5 s and 5 min).
class EtaEstimator {
 public:
  void add(double wall_seconds, double sim_time);
  // NaN until the window holds two samples with simulated time gained.
  double remaining(double t_end) const;

 private:
  std::deque<std::pair<double, double>> samples_;  // (wall, simulated time)
};

// "1m05s", "2h03m", "4.2s"; "?" when not finite.
std::string format_duration(double seconds);

// The banner's lines, without the trailing newline.
std::string run_banner(const Scene& scene, std::size_t particles,
                       const std::filesystem::path& out_dir);

class RunLog {
 public:
  // quiet: nothing at all. Otherwise lines go to stdout and the in-place
  // line to stderr when it is a terminal.
  RunLog(bool quiet, double t_end, double heartbeat_seconds);
  void banner(const std::string& text);
  void step(std::int64_t step, double time, double dt, std::size_t particles, double elapsed);
  void snapshot(const std::string& name, std::int64_t step, double time, double elapsed);
  // Particle updates so far (N per global step), shown beside the step.
  void particle_updates(std::int64_t updates) { particle_updates_ = updates; }
  void finish();

 private:
  void line(const std::string& text);
  std::string position(std::int64_t step, double time, double elapsed) const;

  bool quiet_, terminal_, stdout_terminal_;
  double t_end_, heartbeat_seconds_;
  double last_line_ = 0, last_redraw_ = -1;
  bool redraw_pending_ = false;
  std::int64_t particle_updates_ = 0;
  EtaEstimator eta_;
};

}  // namespace sph
