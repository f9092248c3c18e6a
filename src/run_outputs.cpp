#include "sph/run_outputs.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <regex>
#include <sstream>

#include "sph/atomic_file.hpp"
#include "sph/json.hpp"
#include "sph/provenance.hpp"
#include "sph/registry.hpp"
#include "sph/snapshot.hpp"

namespace sph {

namespace fs = std::filesystem;

namespace {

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
    "total_energy,particle_updates,wall_seconds";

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
          std::count(line.begin(), line.end(), ',') != 11)
        break;
      const std::string field = line.substr(first + 1, second - first - 1);
      std::int64_t row_step = -1;
      const auto [end, error] =
          std::from_chars(field.data(), field.data() + field.size(), row_step);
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

}  // namespace

SnapshotInfo snapshot_info(const Scene& scene, double time, std::int64_t step) {
  const Kernel& kernel = scene.kernel;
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
  info.gamma = scene.eos.gamma;
  info.pressure_energy = scene.formulation == Formulation::pressure_energy;
  return info;
}

std::string snapshot_name(int index) {
  std::ostringstream out;
  out << "snapshot_" << std::setw(4) << std::setfill('0') << index << ".h5";
  return out.str();
}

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

template <int D>
RunOutputs<D>::RunOutputs(const Scene& scene, const fs::path& out_dir, bool overwrite,
                          std::optional<int> keep_through, std::int64_t restart_step)
    : scene_(scene), out_dir_(out_dir), statistics_path_(out_dir / "statistics.csv") {
  prepare_output_directory(out_dir_, overwrite, keep_through);
  // Whole or not at all: a full disk used to leave an empty scene.toml.
  write_file_atomically(out_dir_ / "scene.toml",
                        "# Resolved scene '" + scene.name + "' (defaults filled in), from " +
                            scene.source + "\n" + scene.config.to_toml() + "\n",
                        "scene file");
  const bool append = keep_through && fs::exists(statistics_path_);
  has_restart_row_ = append && cut_statistics(statistics_path_, restart_step);
  statistics_.open(statistics_path_, append ? std::ios::app : std::ios::out);
  if (!statistics_) throw std::runtime_error("cannot write " + statistics_path_.string());
  if (!append || fs::file_size(statistics_path_) == 0) statistics_ << kStatisticsHeader << '\n';
  statistics_ << std::setprecision(17);
}

template <int D>
void RunOutputs<D>::statistics(double time, std::int64_t step, double dt, const Totals& t,
                               std::int64_t particle_updates, double wall_seconds) {
  statistics_ << time << ',' << step << ',' << dt << ',' << t.mass << ',' << t.momentum[0] << ','
              << t.momentum[1] << ',' << t.momentum[2] << ',' << t.kinetic << ',' << t.thermal
              << ',' << t.total_energy() << ',' << particle_updates << ',' << wall_seconds << '\n';
  statistics_.flush();  // a batch job's statistics can be read while it runs
}

// The rows up to a snapshot reach the disk before the snapshot does, so
// that a kill -9 never leaves a snapshot whose rows are lost.
template <int D>
void RunOutputs<D>::flush_statistics() {
  if (!statistics_.flush())
    throw std::runtime_error("cannot write " + statistics_path_.string() + ": " +
                             std::strerror(errno));
  sync_to_disk(statistics_path_);
}

template <int D>
fs::path RunOutputs<D>::snapshot(int index, const Particles<D>& p, const Domain<D>& domain,
                                 double time, std::int64_t step, const Integrator<D>& integrator,
                                 double wall_seconds) {
  flush_statistics();
  const fs::path path = out_dir_ / snapshot_name(index);
  SnapshotInfo info = snapshot_info(scene_, time, step);
  info.run_summary = integrator.counters();
  info.run_summary.emplace_back("wall_seconds", wall_seconds);
  write_snapshot<D>(path, p, domain, info);
  write_xdmf_series(out_dir_ / kSeriesName, snapshots_in(out_dir_));
  return path;
}

template <int D>
typename RunOutputs<D>::Collective RunOutputs<D>::begin_collective_snapshot(
    int index, const Integrator<D>& integrator, double wall_seconds) {
  flush_statistics();
  Collective c;
  c.path = out_dir_ / snapshot_name(index);
  c.temporary = snapshot_temporary_path(c.path);
  c.run_summary = integrator.counters();
  c.run_summary.emplace_back("wall_seconds", wall_seconds);
  return c;
}

template <int D>
void RunOutputs<D>::end_collective_snapshot(const Collective& c) {
  publish_collective_snapshot(c.temporary, c.path);
  write_xdmf_series(out_dir_ / kSeriesName, snapshots_in(out_dir_));
}

template <int D>
void RunOutputs<D>::failure(const Particles<D>& p, const Domain<D>& domain, double time,
                            std::int64_t step, const Integrator<D>& integrator) noexcept {
  statistics_.flush();
  try {
    // The state may be part-way through a step (positions drifted,
    // velocities predicted): mark it so that --restart refuses it.
    SnapshotInfo info = snapshot_info(scene_, time, step);
    info.run_summary = integrator.counters();
    info.run_summary.emplace_back("diagnostic_mid_step", 1.0);
    write_snapshot<D>(out_dir_ / "failure.h5", p, domain, info);
    std::cerr << "wrote diagnostic snapshot " << (out_dir_ / "failure.h5").string() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "could not write a diagnostic snapshot: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "could not write a diagnostic snapshot\n";
  }
}

template <int D>
void RunOutputs<D>::summary(const RunResult& result, const Integrator<D>& integrator) {
  const Scene& scene = scene_;
  auto object = [](const auto& pairs, auto value_text) {
    std::string text = "{";
    for (std::size_t k = 0; k < pairs.size(); ++k)
      text += (k ? ", " : "") + json_string(pairs[k].first) + ": " + value_text(pairs[k].second);
    return text + "}";
  };
  auto raw = [](const std::string& v) { return v; };
  auto number = [](double v) { return json_number(v); };
  std::vector<std::pair<std::string, double>> errors;
  if (result.comparison)
    for (const auto& m : result.comparison->metrics) errors.emplace_back(m.name, m.value);
  std::ostringstream summary;
  summary << "{\n  \"scene\": " << json_string(scene.name) << ",\n  \"dimension\": " << D
          << ",\n  \"particles\": " << result.particles
          << ",\n  \"resolution\": " << json_number(scene.resolution)
          << ",\n  \"kernel\": " << json_string(scene.kernel.name())
          << ",\n  \"eta\": " << json_number(scene.eta)
          << ",\n  \"integrator\": " << json_string(scene.integrator->name)
          << ",\n  \"integrator_settings\": " << object(integrator.settings(), raw)
          << ",\n  \"end_time\": " << json_number(result.end_time)
          << ",\n  \"steps\": " << result.steps
          << ",\n  \"wall_seconds\": " << json_number(result.wall_seconds)
          << ",\n  \"energy_error\": " << json_number(result.energy_error)
          << ",\n  \"momentum_error\": " << json_number(result.momentum_error)
          << ",\n  \"counters\": " << object(result.counters, number)
          << ",\n  \"errors\": " << object(errors, number) << ",\n  \"provenance\": "
          << object(provenance().entries(), [](const std::string& v) { return json_string(v); })
          << "\n}\n";
  flush_statistics();
  write_file_atomically(out_dir_ / "summary.json", summary.str(), "run summary");
}

template class RunOutputs<1>;
template class RunOutputs<2>;
template class RunOutputs<3>;

}  // namespace sph
