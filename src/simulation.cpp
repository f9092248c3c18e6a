#include "sph/simulation.hpp"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstring>
#include <limits>
#include <regex>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "sph/atomic_file.hpp"
#include "sph/budget.hpp"
#include "sph/integrate.hpp"
#include "sph/json.hpp"
#include "sph/provenance.hpp"
#include "sph/run_log.hpp"
#include "sph/snapshot.hpp"

namespace sph {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

constexpr const char* kSeriesName = "snapshots.xmf";  // the run's XDMF time series

// Exactly the names this program writes (and their temporaries, see
// atomic_file.hpp): --overwrite must not delete a user's snapshot_mine.h5,
// and a snapshot_final.h5 beside the run must not stop a restart.
bool is_own_output(const fs::path& p) {
  static const std::regex own(
      R"(\.?((snapshot_[0-9]{4,9}|failure)\.(h5|xmf)|snapshots\.xmf|scene\.toml|summary\.json))"
      R"((\.tmp-[0-9]+)?|statistics\.csv)");
  const std::string name = p.filename().string();
  std::smatch m;
  // A temporary starts with '.', and only temporaries end in .tmp-PID.
  return std::regex_match(name, m, own) && (name[0] == '.') == m[4].matched;
}

// The number in snapshot_NNNN.h5, or nothing for any other name.
std::optional<int> snapshot_index(const fs::path& p) {
  static const std::regex numbered(R"(snapshot_([0-9]{4,9})\.h5)");
  std::smatch m;
  const std::string name = p.filename().string();
  if (!std::regex_match(name, m, numbered)) return std::nullopt;
  return std::stoi(m[1].str());
}

// Every snapshot_NNNN.h5 in the folder, in order: after a restart in the
// run's own folder the series still starts at the beginning of the run.
std::vector<fs::path> snapshots_in(const fs::path& folder) {
  std::vector<fs::path> found;
  for (const auto& entry : fs::directory_iterator(folder))
    if (entry.is_regular_file() && snapshot_index(entry.path())) found.push_back(entry.path());
  std::sort(found.begin(), found.end());
  return found;
}

const char* const kStatisticsHeader =
    "time,step,dt,mass,momentum_x,momentum_y,momentum_z,kinetic_energy,thermal_energy,"
    "total_energy,wall_seconds";

// Cuts statistics.csv back to the rows up to and including `step`, the step
// of the snapshot a run continues from, so that the continued run neither
// repeats nor loses a row; a line half-written when the run was killed goes
// too. Returns whether the row of `step` itself is kept (then the continued
// run must not write it again).
bool cut_statistics(const fs::path& path, std::int64_t step) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::uintmax_t keep = 0;
  bool has_step = false;
  if (std::getline(in, line) && !in.eof() && line == kStatisticsHeader) {
    keep = line.size() + 1;
    while (std::getline(in, line) && !in.eof()) {  // eof: no newline, half-written
      const auto first = line.find(','), second = line.find(',', first + 1);
      if (first == std::string::npos || second == std::string::npos ||
          std::count(line.begin(), line.end(), ',') != 10)
        break;
      const std::string field = line.substr(first + 1, second - first - 1);
      std::int64_t row_step = -1;
      const auto [end, error] = std::from_chars(field.data(), field.data() + field.size(), row_step);
      if (error != std::errc() || end != field.data() + field.size() || row_step > step) break;
      keep += line.size() + 1;
      if (row_step == step) {
        has_step = true;
        break;
      }
    }
  }
  in.close();
  fs::resize_file(path, keep);
  return has_step;
}

// The shortest text that reads back as `x`.
std::string shortest(double x) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof text, x).ptr;
  return std::string(text, end);
}

template <int D>
std::string box_text(const Domain<D>& d, int k) {
  return "[" + shortest(d.lower[k]) + ", " + shortest(d.upper[k]) + ") " +
         (d.periodic(k) ? "periodic" : "open");
}

// A restart snapshot must be a state of this scene: it used to be accepted
// with another kernel, gamma, box or dimension, with coordinates outside the
// box (silently wrapped) and with duplicate IDs. `fresh` is the scene's own
// initial state, which gives the box and the particle count.
template <int D>
void validate_restart(const Snapshot<D>& snap, const InitialState<D>& fresh, const Scene& scene,
                      const Kernel& kernel, const fs::path& path) {
  const std::string from = "--restart " + path.string() + ": ";
  auto refuse = [&](const std::string& what) { throw ConfigError(from + what); };
  if (snap.info.kernel_name != kernel.name())
    refuse("the snapshot was made with kernel '" + snap.info.kernel_name +
           "' but the scene has kernel.name = '" + scene.kernel_name + "'");
  if (scene.eos == "ideal_gas" && snap.info.gamma != scene.gamma)
    refuse("the snapshot has adiabatic index " + shortest(snap.info.gamma) +
           " but the scene has eos.gamma = " + shortest(scene.gamma));
  for (int k = 0; k < D; ++k)
    if (snap.domain.lower[k] != fresh.domain.lower[k] ||
        snap.domain.upper[k] != fresh.domain.upper[k] ||
        snap.domain.boundary[k] != fresh.domain.boundary[k])
      refuse("the snapshot's box on axis " + std::to_string(k) + " is " + box_text(snap.domain, k) +
             " but the scene's is " + box_text(fresh.domain, k));
  const Particles<D>& p = snap.particles;
  if (p.size() != fresh.particles.size())
    refuse("the snapshot has " + std::to_string(p.size()) + " particles but the scene makes " +
           std::to_string(fresh.particles.size()));
  for (Eigen::Index i = 0; i < p.size(); ++i)
    for (int k = 0; k < D; ++k) {
      const double x = p.position(k, i);
      const bool inside = snap.domain.periodic(k)
                              ? x >= snap.domain.lower[k] && x < snap.domain.upper[k]
                              : std::isfinite(x);
      if (!inside)
        refuse("particle " + std::to_string(p.id[i]) + " has coordinate " + std::to_string(k) +
               " = " + shortest(x) + ", outside the box " + box_text(snap.domain, k));
    }
  std::vector<std::int64_t> ids(p.id.data(), p.id.data() + p.size());
  std::sort(ids.begin(), ids.end());
  if (const auto twin = std::adjacent_find(ids.begin(), ids.end()); twin != ids.end())
    refuse("particle ID " + std::to_string(*twin) + " appears more than once");
}

// An upper bound of the first step, from the initial state alone: the CFL
// step is cfl h_i / v_sig,i and the force pass makes v_sig,i at least half
// of c_i + c_j >= c_i / 2 (hydro.cpp), so dt <= 2 cfl h_i / c_i for every i.
template <int D>
double largest_first_step(const Scene& scene, const Particles<D>& p) {
  if (scene.fixed_dt > 0.0) return scene.fixed_dt;
  double bound = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const double c = scene.eos == "isothermal"
                         ? scene.isothermal_sound_speed
                         : std::sqrt(scene.gamma * (scene.gamma - 1.0) *
                                     std::max(p.internal_energy[i], 0.0));
    if (c > 0.0) bound = std::min(bound, 2.0 * scene.cfl * p.smoothing_length[i] / c);
  }
  return bound;
}

std::string snapshot_name(int index) {
  std::ostringstream out;
  out << "snapshot_" << std::setw(4) << std::setfill('0') << index << ".h5";
  return out.str();
}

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
    validate_restart<D>(snap, generate_initial_state<D>(scene), scene,
                        Kernel::from_name(scene.kernel_name, D), *options.restart);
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
  check_run_length(scene, time, largest_first_step(scene, state.particles));
  const Kernel kernel = Kernel::from_name(scene.kernel_name, D);
  RightHandSide<D> rhs(state.domain, kernel,
                       DensitySettings{scene.eta, scene.h_tolerance,
                                       static_cast<int>(scene.h_max_iterations)},
                       EquationOfState::from_name(scene.eos, scene.gamma,
                                                  scene.isothermal_sound_speed),
                       scene.effects);
  auto integrator = make_integrator<D>(scene, rhs);
  // Output index k belongs to output time k (1-based); 0 is the start.
  std::size_t next_output = 0;
  while (next_output < scene.output_times.size() &&
         scene.output_times[next_output] <= time * (1.0 + 1e-14))
    ++next_output;

  // Continuing a run in its own folder keeps what came before the restart
  // point (with --overwrite, which replaces the later outputs). The point is
  // the snapshot's time, not its name, which may be the user's.
  std::optional<int> keep_through;
  if (options.restart && fs::exists(options.out_dir) &&
      fs::equivalent(fs::absolute(*options.restart).parent_path(), options.out_dir))
    keep_through = static_cast<int>(next_output);
  prepare_output_directory(options.out_dir, options.overwrite, keep_through);

  Particles<D>& p = state.particles;
  RunResult result;
  result.particles = static_cast<std::size_t>(p.size());
  RunLog log(options.quiet, scene.t_end, options.heartbeat_seconds);
  log.banner(run_banner(scene, result.particles, options.out_dir));
  // Whole or not at all: a full disk used to leave an empty scene.toml.
  write_file_atomically(options.out_dir / "scene.toml",
                        "# Resolved scene '" + scene.name + "' (defaults filled in), from " +
                            scene.source + "\n" + scene.config.to_toml() + "\n",
                        "scene file");
  const fs::path stats_path = options.out_dir / "statistics.csv";
  const bool append = keep_through && fs::exists(stats_path);
  const bool has_restart_row = append && cut_statistics(stats_path, step);
  std::ofstream stats(stats_path, append ? std::ios::app : std::ios::out);
  if (!stats) throw std::runtime_error("cannot write " + stats_path.string());
  if (!append || fs::file_size(stats_path) == 0) stats << kStatisticsHeader << '\n';
  stats << std::setprecision(17);
  // The rows up to a snapshot reach the disk before the snapshot does, so
  // that a kill -9 never leaves a snapshot whose rows are lost.
  auto flush_statistics = [&] {
    if (!stats.flush())
      throw std::runtime_error("cannot write " + stats_path.string() + ": " +
                               std::strerror(errno));
    sync_to_disk(stats_path);
  };
  auto write_statistics = [&](double dt) {
    const Totals t = compute_totals(p, scene.effects);
    stats << time << ',' << step << ',' << dt << ',' << t.mass << ',' << t.momentum[0] << ','
          << t.momentum[1] << ',' << t.momentum[2] << ',' << t.kinetic << ',' << t.thermal << ','
          << t.total_energy() << ',' << elapsed() << '\n';
    stats.flush();  // a batch job's statistics can be read while it runs
  };
  auto snapshot = [&](const fs::path& path) {
    flush_statistics();
    SnapshotInfo info = make_info<D>(scene, kernel, time, step);
    info.run_summary = integrator->counters();
    info.run_summary.emplace_back("wall_seconds", elapsed());
    write_snapshot<D>(path, p, state.domain, info);
    write_xdmf_series(options.out_dir / kSeriesName, snapshots_in(options.out_dir));
    log.snapshot(path.filename().string(), step, time, elapsed());
    return path;
  };

  try {
    if (options.restart)
      integrator->resume(p, time);
    else
      integrator->initialise(p, time);
    rhs.check_state(p, time, step);
    const Totals start = compute_totals(p, scene.effects);
    if (!options.restart && options.write_initial_snapshot)
      result.snapshots.push_back(snapshot(options.out_dir / snapshot_name(0)));
    if (!has_restart_row) write_statistics(0.0);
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
        log.step(step, time, dt, result.particles, elapsed());
      }
      ++next_output;
      result.snapshots.push_back(snapshot(options.out_dir / snapshot_name(static_cast<int>(next_output))));
    }
    log.finish();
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
    log.finish();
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

  std::ostringstream summary;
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
  flush_statistics();
  write_file_atomically(options.out_dir / "summary.json", summary.str(), "run summary");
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
        if (keep_through && snapshot_index(entry.path()).value_or(-1) >= 0 &&
            *snapshot_index(entry.path()) <= *keep_through)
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
  // A NaN in the compared fields used to give L1 = null and exit 0.
  const Particles<D>& p = snap.particles;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const char* bad = !p.position.col(i).allFinite()   ? "Coordinates"
                      : !p.velocity.col(i).allFinite() ? "Velocities"
                      : !std::isfinite(p.density[i])   ? "Densities"
                      : !std::isfinite(p.pressure[i])  ? "Pressures"
                                                       : nullptr;
    if (bad)
      throw std::runtime_error("snapshot '" + path.string() + "': PartType0/" + bad +
                               " of particle ID " + std::to_string(p.id[i]) +
                               " is not finite; there is nothing to compare");
  }
  out.comparison = compare_with_exact<D>(scene, p, snap.domain, snap.info.time);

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
