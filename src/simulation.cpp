#include "sph/simulation.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "sph/integrate.hpp"
#include "sph/json.hpp"
#include "sph/provenance.hpp"
#include "sph/snapshot.hpp"

namespace sph {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kSeriesName = "snapshots.xmf";  // the run's XDMF time series

bool is_own_output(const fs::path& p) {
  const std::string name = p.filename().string();
  return (name.rfind("snapshot_", 0) == 0 && (p.extension() == ".h5" || p.extension() == ".xmf")) ||
         name == "statistics.csv" || name == "summary.json" || name == "scene.toml" ||
         name == "failure.h5" || name == "failure.xmf" || name == kSeriesName ||
         name.rfind(".snapshot_", 0) == 0 || name.rfind(".failure.", 0) == 0 ||
         name.rfind("." + std::string(kSeriesName), 0) == 0;
}

// Every snapshot_NNNN.h5 in the folder, in order: after a restart in the
// run's own folder the series still starts at the beginning of the run.
std::vector<fs::path> snapshots_in(const fs::path& folder) {
  std::vector<fs::path> found;
  for (const auto& entry : fs::directory_iterator(folder)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && name.rfind("snapshot_", 0) == 0 &&
        entry.path().extension() == ".h5")
      found.push_back(entry.path());
  }
  std::sort(found.begin(), found.end());
  return found;
}

std::string snapshot_name(int index) {
  std::ostringstream out;
  out << "snapshot_" << std::setw(4) << std::setfill('0') << index << ".h5";
  return out.str();
}

std::string format_duration(double seconds) {
  std::ostringstream out;
  if (!std::isfinite(seconds)) return "?";
  const long s = std::lround(seconds);
  if (s >= 3600) out << s / 3600 << "h" << std::setw(2) << std::setfill('0') << (s % 3600) / 60 << "m";
  else if (s >= 60) out << s / 60 << "m" << std::setw(2) << std::setfill('0') << s % 60 << "s";
  else out << std::fixed << std::setprecision(1) << seconds << "s";
  return out.str();
}

// The on-terminal progress line: rewritten in place, at most 5 times a second.
class Progress {
 public:
  explicit Progress(bool enabled) : enabled_(enabled && isatty(fileno(stderr))) {}
  void update(std::int64_t step, double t, double t_end, double dt, std::size_t n, double elapsed,
              bool force = false) {
    if (!enabled_) return;
    const auto now = Clock::now();
    if (!force && now - last_ < std::chrono::milliseconds(200)) return;
    last_ = now;
    const double fraction = t / t_end;
    const double remaining = fraction > 0 ? elapsed * (1.0 - fraction) / fraction : NAN;
    std::fprintf(stderr, "\r\033[Kstep %lld  t %.5g / %.5g  dt %.3g  N %zu  elapsed %s  remaining %s",
                 static_cast<long long>(step), t, t_end, dt, n, format_duration(elapsed).c_str(),
                 format_duration(remaining).c_str());
    std::fflush(stderr);
  }
  void finish() {
    if (enabled_) std::fprintf(stderr, "\n");
  }

 private:
  bool enabled_;
  Clock::time_point last_{};
};

template <int D>
SnapshotInfo make_info(const Scene& scene, const Kernel& kernel, double time, std::int64_t step) {
  SnapshotInfo info;
  info.time = time;
  info.step = step;
  info.scene_name = scene.name;
  info.scene_toml = scene.config.to_toml();
  info.parameters = scene.config.flattened();
  info.kernel_name = kernel.name();
  info.kernel_support = kernel.support();
  info.kernel_standard_deviation = kernel.standard_deviation();
  info.eta = scene.eta;
  info.gamma = scene.gamma;
  return info;
}


template <int D>
RunResult run(const Scene& scene, const RunOptions& options) {
  const auto wall_start = Clock::now();
  provenance();  // fixes the start time recorded in every output
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - wall_start).count(); };

  // Everything that can fail on input is checked before anything is written.
  InitialState<D> state;
  double time = 0.0;
  std::int64_t step = 0;
  if (options.restart) {
    if (snapshot_dimension(*options.restart) != D)
      throw ConfigError(options.restart->string() + " is a " +
                        std::to_string(snapshot_dimension(*options.restart)) +
                        "D snapshot but the scene is " + std::to_string(D) + "D");
    Snapshot<D> snap = read_snapshot<D>(*options.restart);
    for (const auto& [name, value] : snap.info.run_summary)
      if (name == "diagnostic_mid_step" && value != 0.0)
        throw ConfigError(options.restart->string() +
                          " is a diagnostic snapshot of a failed run, written part-way through "
                          "a step: restart from the last snapshot_NNNN.h5 instead");
    state.particles = std::move(snap.particles);
    state.domain = snap.domain;
    time = snap.info.time;
    step = snap.info.step;
    if (time >= scene.t_end)
      throw ConfigError(options.restart->string() + " is at time " + std::to_string(time) +
                        ", not before time.end = " + std::to_string(scene.t_end));
  } else {
    state = generate_initial_state<D>(scene);
  }
  const Kernel kernel = Kernel::from_name(scene.kernel_name, D);
  RightHandSide<D> rhs(state.domain, kernel,
                       DensitySettings{scene.eta, scene.h_tolerance,
                                       static_cast<int>(scene.h_max_iterations)},
                       EquationOfState::from_name(scene.eos, scene.gamma,
                                                  scene.isothermal_sound_speed),
                       scene.effects);
  auto integrator = make_integrator<D>(scene, rhs);
  // Continuing a run in its own folder keeps what came before the restart
  // point (with --overwrite, which replaces the later outputs).
  std::optional<int> keep_through;
  if (options.restart && fs::exists(options.out_dir) &&
      fs::equivalent(fs::absolute(*options.restart).parent_path(), options.out_dir)) {
    const std::string stem = options.restart->stem().string();
    if (stem.rfind("snapshot_", 0) == 0) keep_through = std::stoi(stem.substr(9));
  }
  prepare_output_directory(options.out_dir, options.overwrite, keep_through);

  Particles<D>& p = state.particles;
  RunResult result;
  result.particles = static_cast<std::size_t>(p.size());
  {
    std::ofstream scene_file(options.out_dir / "scene.toml");
    scene_file << "# Resolved scene '" << scene.name << "' (defaults filled in), from "
               << scene.source << "\n"
               << scene.config.to_toml() << "\n";
    if (!scene_file.flush())
      throw std::runtime_error("cannot write " + (options.out_dir / "scene.toml").string());
  }
  const bool append = keep_through && fs::exists(options.out_dir / "statistics.csv");
  std::ofstream stats(options.out_dir / "statistics.csv", append ? std::ios::app : std::ios::out);
  if (!stats) throw std::runtime_error("cannot write " + (options.out_dir / "statistics.csv").string());
  if (!append)
    stats << "time,step,dt,mass,momentum_x,momentum_y,momentum_z,kinetic_energy,thermal_energy,"
             "total_energy,wall_seconds\n";
  stats << std::setprecision(17);
  auto write_statistics = [&](double dt) {
    const Totals t = compute_totals(p, scene.effects);
    stats << time << ',' << step << ',' << dt << ',' << t.mass << ',' << t.momentum[0] << ','
          << t.momentum[1] << ',' << t.momentum[2] << ',' << t.kinetic << ',' << t.thermal << ','
          << t.total_energy() << ',' << elapsed() << '\n';
  };
  auto snapshot = [&](const fs::path& path) {
    SnapshotInfo info = make_info<D>(scene, kernel, time, step);
    info.run_summary = integrator->counters();
    info.run_summary.emplace_back("wall_seconds", elapsed());
    write_snapshot<D>(path, p, state.domain, info);
    write_xdmf_series(options.out_dir / kSeriesName, snapshots_in(options.out_dir));
    return path;
  };

  // Output index k belongs to output time k (1-based); 0 is the start.
  std::size_t next_output = 0;
  while (next_output < scene.output_times.size() &&
         scene.output_times[next_output] <= time * (1.0 + 1e-14))
    ++next_output;

  Progress progress(!options.quiet);
  try {
    if (options.restart)
      integrator->resume(p, time);
    else
      integrator->initialise(p, time);
    rhs.check_state(p, time, step);
    const Totals start = compute_totals(p, scene.effects);
    if (!options.restart && options.write_initial_snapshot)
      result.snapshots.push_back(snapshot(options.out_dir / snapshot_name(0)));
    write_statistics(0.0);
    while (next_output < scene.output_times.size()) {
      const double t_stop = scene.output_times[next_output];
      while (time < t_stop) {
        const double before = time;
        time = integrator->step(p, time, t_stop);
        ++step;
        const double dt = time - before;
        rhs.check_state(p, time, step);
        if (dt < scene.dt_floor && time < t_stop) {
          std::ostringstream out;
          out << "time-step collapse: dt = " << dt << " < time.dt_floor = " << scene.dt_floor
              << " at step " << step << ", time " << time;
          throw StateError(out.str());
        }
        if (step % scene.statistics_every == 0 || time >= t_stop) write_statistics(dt);
        if (step >= scene.max_steps && time < scene.t_end) {
          throw StateError("time.max_steps = " + std::to_string(scene.max_steps) +
                           " reached at time " + std::to_string(time) + " before time.end");
        }
        progress.update(step, time, scene.t_end, dt, result.particles, elapsed());
      }
      ++next_output;
      result.snapshots.push_back(snapshot(options.out_dir / snapshot_name(static_cast<int>(next_output))));
    }
    progress.update(step, time, scene.t_end, integrator->last_step(), result.particles, elapsed(), true);
    progress.finish();
    const Totals end = compute_totals(p, scene.effects);
    result.energy_error = std::abs(end.total_energy() - start.total_energy()) /
                          std::max(std::abs(start.total_energy()), 1e-300);
    double momentum_scale = 0.0;
    for (Eigen::Index i = 0; i < p.size(); ++i)
      momentum_scale += p.mass[i] * p.velocity.col(i).norm();
    for (int k = 0; k < D; ++k)
      result.momentum_error = std::max(result.momentum_error,
                                       std::abs(end.momentum[k] - start.momentum[k]) /
                                           std::max(momentum_scale, 1e-300));
  } catch (const std::exception&) {
    progress.finish();
    stats.flush();
    try {
      // The state may be part-way through a step (positions drifted,
      // velocities predicted): mark it so that --restart refuses it.
      SnapshotInfo info = make_info<D>(scene, kernel, time, step);
      info.run_summary = integrator->counters();
      info.run_summary.emplace_back("diagnostic_mid_step", 1.0);
      write_snapshot<D>(options.out_dir / "failure.h5", p, state.domain, info);
      std::cerr << "wrote diagnostic snapshot " << (options.out_dir / "failure.h5").string()
                << "\n";
    } catch (const std::exception& e) {
      std::cerr << "could not write a diagnostic snapshot: " << e.what() << "\n";
    }
    throw;
  }
  result.wall_seconds = elapsed();
  result.steps = step;
  result.end_time = time;
  result.counters = integrator->counters();
  if (rhs.evaluations() > 0 && p.size() > 0) {
    const double per = static_cast<double>(rhs.evaluations()) * static_cast<double>(p.size());
    result.counters.emplace_back("h_iterations_per_particle", rhs.density_iterations() / per);
    result.counters.emplace_back("neighbours_per_particle", rhs.pair_interactions() / per);
  }
  result.comparison = compare_with_exact<D>(scene, p, state.domain, time);

  std::ofstream summary(options.out_dir / "summary.json");
  summary << "{\n  \"scene\": " << json_string(scene.name) << ",\n  \"dimension\": " << D
          << ",\n  \"particles\": " << result.particles << ",\n  \"resolution\": "
          << json_number(scene.resolution) << ",\n  \"kernel\": " << json_string(scene.kernel_name)
          << ",\n  \"eta\": " << json_number(scene.eta) << ",\n  \"integrator\": "
          << json_string(scene.integrator) << ",\n  \"method\": " << json_string(scene.method)
          << ",\n  \"rtol\": " << json_number(scene.rtol) << ",\n  \"end_time\": "
          << json_number(time) << ",\n  \"steps\": " << step << ",\n  \"wall_seconds\": "
          << json_number(result.wall_seconds) << ",\n  \"energy_error\": "
          << json_number(result.energy_error) << ",\n  \"momentum_error\": "
          << json_number(result.momentum_error) << ",\n  \"counters\": {";
  for (std::size_t k = 0; k < result.counters.size(); ++k)
    summary << (k ? ", " : "") << json_string(result.counters[k].first)
            << ": " << json_number(result.counters[k].second);
  summary << "},\n  \"errors\": {";
  if (result.comparison)
    for (std::size_t k = 0; k < result.comparison->metrics.size(); ++k)
      summary << (k ? ", " : "") << json_string(result.comparison->metrics[k].name)
              << ": " << json_number(result.comparison->metrics[k].value);
  summary << "},\n  \"provenance\": {";
  const auto entries = provenance().entries();
  for (std::size_t k = 0; k < entries.size(); ++k)
    summary << (k ? ", " : "") << json_string(entries[k].first) << ": "
            << json_string(entries[k].second);
  summary << "}\n}\n";
  if (!summary.flush() || !stats.flush())
    throw std::runtime_error("cannot write summary.json or statistics.csv in " +
                             options.out_dir.string());
  return result;
}

}  // namespace

void prepare_output_directory(const fs::path& out_dir, bool overwrite,
                              std::optional<int> keep_through) {
  if (fs::exists(out_dir)) {
    if (!fs::is_directory(out_dir))
      throw ConfigError("output path " + out_dir.string() + " exists and is not a folder");
    const bool empty = fs::is_empty(out_dir);
    if (!empty && !overwrite)
      throw ConfigError("output folder " + out_dir.string() +
                        " already exists and is not empty; pass --overwrite to replace its "
                        "results" +
                        (keep_through ? std::string(" after the restart snapshot") : "") +
                        ", or choose another --out");
    if (!empty)
      for (const auto& entry : fs::directory_iterator(out_dir)) {
        if (!entry.is_regular_file() || !is_own_output(entry.path())) continue;
        const std::string name = entry.path().filename().string();
        if (keep_through && (name == "statistics.csv" || name == "scene.toml")) continue;
        if (keep_through && name.rfind("snapshot_", 0) == 0 &&
            std::stoi(name.substr(9)) <= *keep_through)
          continue;
        fs::remove(entry.path());
      }
  }
  fs::create_directories(out_dir);
}

RunResult run_scene(const Scene& scene, const RunOptions& options) {
  switch (scene.dimension) {
    case 1: return run<1>(scene, options);
    case 2: return run<2>(scene, options);
    default: return run<3>(scene, options);
  }
}

namespace {
template <int D>
SnapshotComparison compare_impl(const fs::path& path, std::optional<fs::path> profile_csv,
                                int samples) {
  Snapshot<D> snap = read_snapshot<D>(path);
  const Scene scene = load_scene_text(snap.info.scene_toml, snap.info.scene_name,
                                      path.string() + " (stored scene)");
  SnapshotComparison out;
  out.scene_name = scene.name;
  out.generator = scene.generator;
  out.dimension = D;
  out.time = snap.info.time;
  out.particles = static_cast<std::size_t>(snap.particles.size());
  out.comparison = compare_with_exact<D>(scene, snap.particles, snap.domain, snap.info.time);
  if (profile_csv) {
    const ProblemGenerator& g = find_generator(scene.generator);
    if (!g.profile)
      throw ConfigError("problem '" + scene.generator + "' has no exact solution to sample");
    const ExactProfile profile = g.profile(scene, snap.info.time, samples);
    std::ofstream csv(*profile_csv);
    csv << std::setprecision(17) << profile.coordinate;
    for (const auto& c : profile.columns) csv << ',' << c;
    csv << '\n';
    for (const auto& row : profile.rows) {
      for (std::size_t k = 0; k < row.size(); ++k) csv << (k ? "," : "") << row[k];
      csv << '\n';
    }
    if (!csv) throw std::runtime_error("cannot write " + profile_csv->string());
  }
  return out;
}
}  // namespace

SnapshotComparison compare_snapshot(const fs::path& snapshot, std::optional<fs::path> profile_csv,
                                    int samples) {
  switch (snapshot_dimension(snapshot)) {
    case 1: return compare_impl<1>(snapshot, profile_csv, samples);
    case 2: return compare_impl<2>(snapshot, profile_csv, samples);
    case 3: return compare_impl<3>(snapshot, profile_csv, samples);
  }
  throw std::runtime_error(snapshot.string() + ": Header/Dimension is not 1, 2 or 3");
}

}  // namespace sph
