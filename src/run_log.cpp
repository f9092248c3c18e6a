#include "sph/run_log.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <sstream>

#include "sph/provenance.hpp"
#include "sph/registry.hpp"

namespace sph {

void EtaEstimator::add(double wall_seconds, double sim_time) {
  // Thinned to a sample per 50 ms, so that a window of minutes stays small.
  if (!samples_.empty() && wall_seconds - samples_.back().first < 0.05) {
    samples_.back().second = std::max(samples_.back().second, sim_time);
    return;
  }
  samples_.emplace_back(wall_seconds, sim_time);
  const double window = std::clamp(0.2 * wall_seconds, 5.0, 300.0);
  while (samples_.size() > 2 && wall_seconds - samples_[1].first >= window) samples_.pop_front();
}

double EtaEstimator::remaining(double t_end) const {
  if (samples_.size() < 2) return NAN;
  const auto& [wall0, t0] = samples_.front();
  const auto& [wall1, t1] = samples_.back();
  if (t1 <= t0 || wall1 <= wall0) return NAN;
  return std::max(t_end - t1, 0.0) * (wall1 - wall0) / (t1 - t0);
}

std::string format_duration(double seconds) {
  std::ostringstream out;
  if (!std::isfinite(seconds)) return "?";
  const long s = std::lround(seconds);
  if (s >= 3600)
    out << s / 3600 << "h" << std::setw(2) << std::setfill('0') << (s % 3600) / 60 << "m";
  else if (s >= 60)
    out << s / 60 << "m" << std::setw(2) << std::setfill('0') << s % 60 << "s";
  else
    out << std::fixed << std::setprecision(1) << seconds << "s";
  return out.str();
}

std::string run_banner(const Scene& scene, std::size_t particles,
                       const std::filesystem::path& out_dir) {
  const Provenance& p = provenance();
  std::ostringstream out;
  std::string effects;
  for (const auto& name : scene.effects.enabled) effects += (effects.empty() ? "" : ", ") + name;
  out << "sph " << p.version << " (" << p.git_revision << ")  scene '" << scene.name << "' from "
      << scene.source << "\n"
      << "  problem     " << scene.generator << ", " << scene.dimension << "D, N = " << particles
      << ", resolution " << scene.resolution << ", to t = " << scene.t_end << "\n"
      << "  kernel      " << scene.kernel.name() << ", eta " << scene.eta << "\n"
      << "  integrator  " << scene.integrator->name;
  // The integrator's own keys, as the scene resolved them (ARKODE: method, rtol, ...).
  for (const KeySpec& key : scene.integrator->keys())
    out << ", " << key.path.substr(key.path.rfind('.') + 1) << " "
        << scene.config.to_text(key.path);
  out << ", cfl " << scene.time_steps.cfl << "\n"
      << "  effects     " << (effects.empty() ? "none" : effects) << "\n"
      << "  threads     " << p.threads << " (OpenMP), host " << p.host << ", started "
      << p.start_time << "\n"
      << "  output      " << out_dir.string();
  return out.str();
}

RunLog::RunLog(bool quiet, double t_end, double heartbeat_seconds)
    : quiet_(quiet),
      terminal_(!quiet && isatty(fileno(stderr))),
      stdout_terminal_(isatty(fileno(stdout))),
      t_end_(t_end),
      heartbeat_seconds_(heartbeat_seconds) {}

void RunLog::line(const std::string& text) {
  if (quiet_) return;
  if (terminal_) std::fputs("\r\033[K", stderr);  // the in-place line gives way
  std::fputs(text.c_str(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);  // a batch log shows it now, not at exit
  redraw_pending_ = true;
}

void RunLog::banner(const std::string& text) {
  line(text);
}

std::string RunLog::position(std::int64_t step, double time, double elapsed) const {
  char text[200];
  std::snprintf(text, sizeof text,
                "step %lld  t %.5g / %.5g (%.0f%%)  updates %.4g  elapsed %s  ETA %s",
                static_cast<long long>(step), time, t_end_, 100.0 * time / t_end_,
                static_cast<double>(particle_updates_), format_duration(elapsed).c_str(),
                format_duration(eta_.remaining(t_end_)).c_str());
  return text;
}

void RunLog::step(std::int64_t step, double time, double dt, std::size_t particles,
                  double elapsed) {
  if (quiet_) return;
  eta_.add(elapsed, time);
  if (!stdout_terminal_ && elapsed - last_line_ >= heartbeat_seconds_) {
    last_line_ = elapsed;
    char tail[64];
    std::snprintf(tail, sizeof tail, "  dt %.3g", dt);
    line(position(step, time, elapsed) + tail);
  }
  // On a terminal: rewritten in place, at most 5 times a second.
  if (terminal_ && (redraw_pending_ || elapsed - last_redraw_ >= 0.2)) {
    last_redraw_ = elapsed;
    redraw_pending_ = false;
    std::fprintf(stderr, "\r\033[K%s  dt %.3g  N %zu", position(step, time, elapsed).c_str(), dt,
                 particles);
    std::fflush(stderr);
  }
}

void RunLog::snapshot(const std::string& name, std::int64_t step, double time, double elapsed) {
  if (quiet_) return;
  eta_.add(elapsed, time);
  last_line_ = elapsed;
  line("wrote " + name + "  " + position(step, time, elapsed));
}

void RunLog::finish() {
  if (terminal_ && last_redraw_ >= 0) std::fputs("\r\033[K", stderr);
  std::fflush(stderr);
}

}  // namespace sph
