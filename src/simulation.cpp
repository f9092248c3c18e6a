#include "sph/simulation.hpp"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

#include "sph/budget.hpp"
#include "sph/parallel/communicator.hpp"
#include "sph/parallel/decomposition.hpp"
#include "sph/provenance.hpp"
#include "sph/registry.hpp"
#include "sph/run_log.hpp"
#include "sph/run_outputs.hpp"
#include "sph/snapshot.hpp"
#include "sph/solver.hpp"

namespace sph {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

// The shortest text that reads back as `x`.
std::string shortest(double x) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof text, x).ptr;
  return std::string(text, end);
}

template <int D>
std::string box_text(const Domain<D>& d, int k) {
  std::string text = "[";  // appended piece by piece: GCC 12 warns (-Wrestrict) on "[" + string
  text += shortest(d.lower[k]);
  text += ", ";
  text += shortest(d.upper[k]);
  text += d.periodic(k) ? ") periodic" : ") open";
  return text;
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
           "' but the scene has kernel.name = '" + scene.kernel.name() + "'");
  if (scene.eos.kind == EquationOfState::Kind::ideal_gas && snap.info.gamma != scene.eos.gamma)
    refuse("the snapshot has adiabatic index " + shortest(snap.info.gamma) +
           " but the scene has eos.gamma = " + shortest(scene.eos.gamma));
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
    const double c = scene.eos.kind == EquationOfState::Kind::isothermal
                         ? scene.eos.sound_speed
                         : std::sqrt(scene.eos.gamma * (scene.eos.gamma - 1.0) *
                                     std::max(p.internal_energy[i], 0.0));
    if (c > 0.0) bound = std::min(bound, 2.0 * scene.time_steps.cfl * p.smoothing_length[i] / c);
  }
  return bound;
}

// Where a run starts: the scene's own initial state, or a restart snapshot
// checked against it. Everything that can fail on input is checked here,
// before anything is written.
template <int D>
struct Start {
  InitialState<D> state;
  double time = 0.0;
  std::int64_t step = 0;
};

template <int D>
Start<D> starting_state(const Scene& scene, const RunOptions& options) {
  Start<D> start;
  if (!options.restart) {
    start.state = generate_initial_state<D>(scene);
    return start;
  }
  const fs::path& path = *options.restart;
  if (snapshot_dimension(path) != D)
    throw ConfigError(path.string() + " is a " + std::to_string(snapshot_dimension(path)) +
                      "D snapshot but the scene is " + std::to_string(D) + "D");
  Snapshot<D> snap = read_snapshot<D>(path);
  for (const auto& [name, value] : snap.info.run_summary)
    if (name == "diagnostic_mid_step" && value != 0.0)
      throw ConfigError(path.string() +
                        " is a diagnostic snapshot of a failed run, written part-way through "
                        "a step: restart from the last snapshot_NNNN.h5 instead");
  validate_restart<D>(snap, generate_initial_state<D>(scene), scene, scene.kernel, path);
  start.state.particles = std::move(snap.particles);
  start.state.domain = snap.domain;
  start.time = snap.info.time;
  start.step = snap.info.step;
  if (start.time >= scene.t_end)
    throw ConfigError(path.string() + " is at time " + std::to_string(start.time) +
                      ", not before time.end = " + std::to_string(scene.t_end));
  return start;
}

// max_k |P_k,end - P_k,start| / Σ m |v|, with `scale` = Σ m |v| at the end.
double momentum_error(double scale, const Totals& start, const Totals& end, int dimension) {
  double error = 0.0;
  for (int k = 0; k < dimension; ++k)
    error =
        std::max(error, std::abs(end.momentum[k] - start.momentum[k]) / std::max(scale, 1e-300));
  return error;
}

// A run on more than one rank supports what Decomposition distributes: the
// leapfrog, with global or individual steps (ARKODE would need a parallel
// vector and error norm).
void check_distributable(const Scene& scene, int ranks) {
  if (scene.formulation == Formulation::pressure_energy)
    throw ConfigError("running on " + std::to_string(ranks) +
                      " ranks: density.formulation = \"pressure_energy\" runs on one rank only "
                      "(the halo exchange does not carry P-bar); use one rank or "
                      "density.formulation = \"density_energy\"");
  if (scene.integrator->name != "leapfrog")
    throw ConfigError("running on " + std::to_string(ranks) + " ranks: integrator.name = '" +
                      scene.integrator->name +
                      "' runs on one rank only; use integrator.name = \"leapfrog\" or one rank");
}

// The conserved totals over every rank (rank-ordered sums of each rank's
// totals: the last bits differ from one process's sum).
template <int D>
Totals global_totals(const Communicator& comm, const Particles<D>& p, const EffectSet<D>& effects) {
  Totals t = compute_totals(p, effects);
  if (comm.size() == 1) return t;
  t.mass = comm.sum(t.mass);
  t.kinetic = comm.sum(t.kinetic);
  t.thermal = comm.sum(t.thermal);
  t.potential = comm.sum(t.potential);
  for (double& m : t.momentum) m = comm.sum(m);
  return t;
}

// A run summary as text and back, exactly (17 significant digits), to
// send rank 0's to the others.
std::string encode_summary(const std::vector<std::pair<std::string, double>>& summary) {
  std::ostringstream out;
  out.precision(17);
  for (const auto& [name, value] : summary) out << name << '\t' << value << '\n';
  return out.str();
}

std::vector<std::pair<std::string, double>> decode_summary(const std::string& text) {
  std::vector<std::pair<std::string, double>> summary;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t tab = line.find('\t');
    summary.emplace_back(line.substr(0, tab), std::strtod(line.c_str() + tab + 1, nullptr));
  }
  return summary;
}

// The integrator counters that count particles (every rank has them),
// summed over the ranks into `into` (rank 0's counters, say). The
// bin_K_particles histograms stay as they are: their bins differ by rank.
// Collective.
void sum_over_ranks(const Communicator& comm,
                    const std::vector<std::pair<std::string, double>>& own,
                    std::vector<std::pair<std::string, double>>& into) {
  if (comm.size() == 1) return;
  for (const char* counted : {"particle_updates", "wake_ups"}) {
    double mine = 0.0;
    bool present = false;
    for (const auto& [name, value] : own)
      if (name == counted) mine = value, present = true;
    if (!present) continue;  // the same integrator on every rank: absent on all
    const double total = static_cast<double>(comm.sum(static_cast<std::int64_t>(mine)));
    for (auto& [name, value] : into)
      if (name == counted) value = total;
  }
}

// Runs `work` on every rank; a failure on any rank is thrown on all
// (Communicator::agree). On one rank, `work` runs as it is.
template <class Work>
void on_every_rank(const Communicator& comm, Work&& work) {
  if (comm.size() == 1) {
    work();
    return;
  }
  std::string error;
  bool config = false;
  try {
    work();
  } catch (const AgreedError&) {
    throw;
  } catch (const ConfigError& e) {
    error = e.what();
    config = true;
  } catch (const std::exception& e) {
    error = std::string(e.what()).empty() ? "failed" : e.what();
  }
  comm.agree(error, config);
}

template <int D>
RunResult run(const Scene& scene, const RunOptions& options) {
  const auto wall_start = Clock::now();
  provenance();  // fixes the start time recorded in every output
  auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - wall_start).count(); };
  const Communicator& comm = Communicator::world();
  const bool distributed = comm.size() > 1;
  const bool root = comm.root();

  // Every rank builds (or reads) the whole starting state, then keeps its part.
  Start<D> start;
  on_every_rank(comm, [&] {
    start = starting_state<D>(scene, options);
    check_run_length(scene, start.time, largest_first_step(scene, start.state.particles));
    if (distributed) check_distributable(scene, comm.size());
  });
  double time = start.time;
  std::int64_t step = start.step;
  Particles<D>& p = start.state.particles;
  const Domain<D>& domain = start.state.domain;
  const std::size_t total_particles = static_cast<std::size_t>(p.size());
  Solver<D> solver(scene, domain);
  RightHandSide<D>& rhs = solver.rhs();
  Integrator<D>& integrator = solver.integrator();
  std::optional<Decomposition<D>> decomposition;
  if (distributed) {
    decomposition.emplace(comm, domain, scene.kernel.support(), scene.eta, scene.rebalance);
    p = decomposition->distribute(p);  // the same ConfigError on every rank, or none
    rhs.distribute(&*decomposition);
  }
  // Every particle on rank 0 (collective), for what is written.
  auto everything = [&]() -> Particles<D> {
    return distributed ? decomposition->gather(p) : Particles<D>();
  };

  // Output index k belongs to output time k (1-based); 0 is the start.
  std::size_t next_output = 0;
  while (next_output < scene.output_times.size() &&
         scene.output_times[next_output] <= time * (1.0 + 1e-14))
    ++next_output;
  // Continuing a run in its own folder keeps what came before the restart
  // point (with --overwrite, which replaces the later outputs). The point is
  // the snapshot's time, not its name, which may be the user's.
  std::optional<int> keep_through;
  std::optional<RunOutputs<D>> outputs;  // rank 0 writes everything
  on_every_rank(comm, [&] {
    if (!root) return;
    if (options.restart && fs::exists(options.out_dir) &&
        fs::equivalent(fs::absolute(*options.restart).parent_path(), options.out_dir))
      keep_through = static_cast<int>(next_output);
    outputs.emplace(scene, options.out_dir, options.overwrite, keep_through, step);
  });

  RunResult result;
  result.particles = total_particles;
  RunLog log(options.quiet || !root, scene.t_end, options.heartbeat_seconds);
  log.banner(run_banner(scene, result.particles, options.out_dir));
  auto snapshot = [&](int index) {
    if (!distributed) {
      const fs::path path = outputs->snapshot(index, p, domain, time, step, integrator, elapsed());
      log.snapshot(path.filename().string(), step, time, elapsed());
      result.snapshots.push_back(path);
      return;
    }
    // Rank 0 names the file and its records; every rank writes its run of
    // the particles in ID order at once (parallel HDF5); rank 0 publishes it.
    typename RunOutputs<D>::Collective pending;
    on_every_rank(comm, [&] {
      if (root) pending = outputs->begin_collective_snapshot(index, integrator, elapsed());
    });
    const fs::path temporary = comm.broadcast(pending.temporary.string());
    SnapshotInfo info = snapshot_info(scene, time, step);
    info.run_summary = decode_summary(comm.broadcast(encode_summary(pending.run_summary)));
    sum_over_ranks(comm, integrator.counters(), info.run_summary);
    std::int64_t offset = 0, total = 0;
    const Particles<D> slice = decomposition->slice_by_id(p, offset, total);
    try {
      on_every_rank(comm, [&] {
        write_snapshot_collective<D>(temporary, slice, offset, total, domain, info);
      });
    } catch (const AgreedError&) {
      std::error_code ignored;
      if (root) fs::remove(temporary, ignored);
      throw;
    }
    on_every_rank(comm, [&] {
      if (!root) return;
      outputs->end_collective_snapshot(pending);
      log.snapshot(pending.path.filename().string(), step, time, elapsed());
      result.snapshots.push_back(pending.path);
    });
  };
  // Each row counts the particle updates since the row before (rows are
  // written at every snapshot, so a restart starts from a row).
  std::int64_t updates_at_last_row = 0;
  auto statistics = [&](double dt) {
    const Totals totals = global_totals(comm, p, rhs.effects());
    const std::int64_t updates = comm.sum(rhs.particle_updates());
    on_every_rank(comm, [&] {
      if (root)
        outputs->statistics(time, step, dt, totals, updates - updates_at_last_row, elapsed());
    });
    updates_at_last_row = updates;
  };
  auto check_state = [&] { on_every_rank(comm, [&] { rhs.check_state(p, time, step); }); };

  Totals totals_start;
  try {
    if (options.restart)
      integrator.resume(p, time);
    else
      integrator.initialise(p, time);
    check_state();
    totals_start = global_totals(comm, p, rhs.effects());
    if (!options.restart && options.write_initial_snapshot) snapshot(0);
    // Rank 0 alone knows whether the folder has a row to continue from; the
    // others join the sums either way.
    if (comm.max(root && outputs->has_restart_row() ? 1.0 : 0.0) == 0.0) statistics(0.0);
    for (; next_output < scene.output_times.size(); ++next_output) {
      const double t_stop = scene.output_times[next_output];
      while (time < t_stop) {
        const double before = time;
        time = integrator.step(p, time, t_stop);
        ++step;
        const double dt = time - before;
        check_state();
        if (distributed && integrator.synchronised()) decomposition->migrate(p);
        if (dt < scene.dt_floor && time < t_stop) {
          std::ostringstream out;
          out << "time-step collapse: dt = " << dt << " < time.dt_floor = " << scene.dt_floor
              << " at step " << step << ", time " << time;
          throw StateError(out.str());
        }
        if (step % scene.statistics_every == 0 || time >= t_stop) statistics(dt);
        if (step >= scene.max_steps && time < scene.t_end)
          throw StateError("time.max_steps = " + std::to_string(scene.max_steps) +
                           " reached at time " + std::to_string(time) + " before time.end");
        log.particle_updates(rhs.particle_updates());
        log.step(step, time, dt, result.particles, elapsed());
      }
      snapshot(static_cast<int>(next_output) + 1);
    }
    log.finish();
  } catch (const std::exception& e) {
    log.finish();
    if (distributed && !dynamic_cast<const AgreedError*>(&e) &&
        !dynamic_cast<const StateError*>(&e)) {
      // Not known to every rank: the others may be waiting for this one.
      comm.abort("rank " + std::to_string(comm.rank()) + ": " + e.what());
    }
    // Every rank is here with the same error: write what rank 0 can.
    Particles<D> all = everything();
    if (root) outputs->failure(distributed ? all : p, domain, time, step, integrator);
    throw;
  }
  Particles<D> all = everything();
  const Particles<D>& whole = distributed ? all : p;
  const Totals totals_end = global_totals(comm, p, rhs.effects());
  result.energy_error = std::abs(totals_end.total_energy() - totals_start.total_energy()) /
                        std::max(std::abs(totals_start.total_energy()), 1e-300);
  const double scale_local = [&] {
    double scale = 0.0;
    for (Eigen::Index i = 0; i < p.size(); ++i) scale += p.mass[i] * p.velocity.col(i).norm();
    return scale;
  }();
  result.momentum_error = momentum_error(comm.sum(scale_local), totals_start, totals_end, D);
  result.wall_seconds = elapsed();
  result.steps = step;
  result.end_time = time;
  result.counters = integrator.counters();
  // Counts over every rank.
  const std::int64_t updates = comm.sum(rhs.particle_updates());
  const std::int64_t iterations = comm.sum(rhs.density_iterations());
  const std::int64_t pairs = comm.sum(rhs.pair_interactions());
  sum_over_ranks(comm, integrator.counters(), result.counters);
  if (updates > 0) {
    // Per particle update: N per global step, the active ones with individual steps.
    const double per = static_cast<double>(updates);
    result.counters.emplace_back("h_iterations_per_particle", iterations / per);
    result.counters.emplace_back("neighbours_per_particle", pairs / per);
    // How the density pass found its candidates (density.list_skin): from a
    // kept list, a list built anew, or a search of the cells.
    const GatherCache<D>& cache = rhs.gather_cache();
    const std::int64_t reused = comm.sum(cache.reused), built = comm.sum(cache.built),
                       searched = comm.sum(cache.searched);
    const double found = static_cast<double>(reused + built + searched);
    if (found > 0) {
      result.counters.emplace_back("density_lists_reused", reused / found);
      result.counters.emplace_back("density_lists_built", built / found);
      result.counters.emplace_back("density_epochs", comm.max(static_cast<double>(cache.epochs)));
    }
  }
  if (distributed) {
    // What spreading the run cost (tools/mpi_scaling reads these).
    const auto& t = decomposition->traffic();
    const double owned = static_cast<double>(comm.sum(t.owned));
    result.counters.emplace_back("halo_per_owned", owned > 0 ? comm.sum(t.halo) / owned : 0.0);
    result.counters.emplace_back("halo_bytes_per_step_per_rank",
                                 static_cast<double>(comm.sum(t.bytes_sent)) / comm.size() /
                                     std::max<double>(1, step - start.step));
    result.counters.emplace_back("migrated", static_cast<double>(comm.sum(t.migrated)));
    result.counters.emplace_back("repartitions", static_cast<double>(t.repartitions));
    result.counters.emplace_back("halo_retries", static_cast<double>(t.retries));
  }
  on_every_rank(comm, [&] {
    if (!root) return;
    result.comparison = compare_with_exact<D>(scene, whole, domain, time);
    outputs->summary(result, integrator);
  });
  return result;
}

}  // namespace

RunResult run_scene(const Scene& scene, const RunOptions& options) {
  switch (scene.dimension) {
    case 1:
      return run<1>(scene, options);
    case 2:
      return run<2>(scene, options);
    default:
      return run<3>(scene, options);
  }
}

namespace {
template <int D>
SnapshotComparison compare_impl(const fs::path& path, std::optional<fs::path> profile_csv,
                                int samples) {
  Snapshot<D> snap = read_snapshot<D>(path);
  const Scene scene = load_stored_scene(snap.info.scene_toml, snap.info.scene_name,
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
    const ProblemGenerator& g = *scene.problem;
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
    case 1:
      return compare_impl<1>(snapshot, profile_csv, samples);
    case 2:
      return compare_impl<2>(snapshot, profile_csv, samples);
    case 3:
      return compare_impl<3>(snapshot, profile_csv, samples);
  }
  throw std::runtime_error(snapshot.string() + ": Header/Dimension is not 1, 2 or 3");
}

}  // namespace sph
