#include "sph/scene.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "sph/budget.hpp"
#include "sph/choices.hpp"
#include "sph/registry.hpp"

namespace sph {

namespace {

std::string join(const std::vector<std::string>& words) {
  std::string out;
  for (std::size_t i = 0; i < words.size(); ++i) out += (i ? ", " : "") + words[i];
  return out;
}

// The keys every scene shares. Each description is what `--dry-run` and the
// error messages show.
Schema common_keys() {
  return {
      required_string_key("problem.generator", "which problem builds the particles",
                          problem_generator_names()),
      string_key("problem.description", "", "one line shown by `sph list`"),
      integer_key("problem.dimension", 1, "number of spatial dimensions", 1, 3),
      positive_key("problem.resolution", 100.0,
                   "particles per unit length in the densest region (N grows as resolution^D)"),
      real_key("problem.jitter", 0.0, "random displacement of the initial lattice, in spacings",
               0.0, 0.5),
      integer_key("problem.seed", 1, "seed of the random jitter", 0),
      positive_key("time.end", 1.0, "end time of the run"),
      positive_key("time.dt_floor", 1e-12,
                   "a step below this is an error (time-step collapse); below time.end"),
      integer_key("time.max_steps", 10000000, "a run needing more steps stops with an error", 1),
      real_key("output.every", 0.0, "interval between snapshots; 0 writes only at time.end", 0.0),
      real_list_key("output.times", "[]", "explicit snapshot times (override output.every)"),
      integer_key("output.statistics_every", 1, "steps between rows of statistics.csv", 1),
      string_key("kernel.name", "cubic_spline", "smoothing kernel", names_of(kernel_entries())),
      // Beyond eta = 5 a 3D cubic spline has thousands of neighbours.
      real_key("kernel.eta", 1.2,
               "h = eta (m/rho)^(1/D); when absent, the kernel's default for the dimension "
               "(cubic spline: 1.05, 1.2, 1.28 in 1D, 2D, 3D; see the README)",
               0.0, 5.0, true),
      real_key("density.tolerance", 1e-6, "relative convergence of the h iteration", 0.0, 0.1,
               true),
      integer_key("density.max_iterations", 50, "limit of the h iteration per particle", 1, 1000),
      real_key("density.list_skin", 0.15,
               "candidate lists kept between steps reach this fraction beyond the gather radius "
               "(0: none kept); the results are the same, only the search's cost changes",
               0.0, 1.0),
      string_key("density.formulation", "density_energy",
                 "density_energy: force from P(rho, u); pressure_energy: from the kernel sum "
                 "of (gamma - 1) m u (Hopkins 2013), smooth across contacts (ideal gas, "
                 "global steps, one rank)",
                 formulation_names()),
      real_key("parallel.rebalance", 1.2,
               "on several ranks (MPI): cut the box again when the busiest rank has this many "
               "times the mean work; the results are the same, only the balance changes",
               1.0, 100.0),
      string_key("integrator.name", "leapfrog", "time integrator", names_of(integrator_entries())),
      real_key("integrator.cfl", 0.3, "Courant number C_cour: dt <= C_cour h / v_sig", 0.0, 1.0,
               true),
      real_key("integrator.force_factor", 0.25, "C_force: dt <= C_force sqrt(h/|a|)", 0.0, 1.0,
               true),
      real_key("integrator.fixed_dt", 0.0,
               "a fixed step instead of the CFL step (arkode: no error control)", 0.0),
      string_key("eos.name", "ideal_gas", "equation of state",
                 names_of(equation_of_state_entries())),
      // Gases have 1 < gamma <= 3 (3: one degree of freedom); 10 leaves room.
      real_key("eos.gamma", 5.0 / 3.0, "adiabatic index of the ideal gas", 1.0, 10.0, true),
      positive_key("eos.sound_speed", 1.0, "isothermal sound speed"),
      string_list_key("effects.enabled", "[]", "effects to compute; nothing else is computed",
                      names_of(effect_entries())),
  };
}

std::vector<std::string> raw_string_list(const toml::table& document, const std::string& path) {
  std::vector<std::string> out;
  if (const toml::array* list = document.at_path(path).as_array())
    for (const auto& entry : *list)
      if (const auto* s = entry.as_string()) out.push_back(s->get());
  return out;
}

std::string line_of(const toml::node* node, const std::string& source) {
  if (!node || node->source().begin.line == 0) return source;
  return source + ":" + std::to_string(node->source().begin.line);
}

// Keys that have moved: the message names the new place.
void refuse_moved_keys(const toml::table& document, const std::string& source) {
  for (const char* key : {"method", "rtol", "atol", "max_steps"}) {
    const std::string old_path = std::string("integrator.") + key;
    if (const toml::node* node = document.at_path(old_path).node())
      throw ConfigError(line_of(node, source) + ": '" + old_path +
                        "' is ARKODE's own key and now lives in its table: write "
                        "'integrator.arkode." +
                        key + "' ([integrator.arkode] " + key + " = ...)");
  }
}

// A parameter table of a component that is not chosen is a mistake the user
// must hear about: it would otherwise be silently ignored. `kind` is the
// table holding the components' tables ("effects", "integrator"), `what`
// the word for one ("effect"), `chosen_text` how the choice reads in the
// message ("effects.enabled = [...]").
void refuse_unchosen_tables(const toml::table& document, const std::string& source,
                            const std::string& kind, const std::string& what,
                            const std::vector<std::string>& known,
                            const std::vector<std::string>& chosen, const std::string& chosen_text,
                            const std::string& remedy) {
  const toml::table* table = document.at_path(kind).as_table();
  if (!table) return;
  for (auto&& [key, value] : *table) {
    const std::string name(key.str());
    if (!value.is_table()) continue;
    const bool is_known = std::find(known.begin(), known.end(), name) != known.end();
    const bool is_chosen = std::find(chosen.begin(), chosen.end(), name) != chosen.end();
    if (!is_known)
      throw ConfigError(line_of(&value, source) + ": [" + kind + "." + name +
                        "] names an unknown " + what + "; known " + what + "s: " + join(known));
    if (!is_chosen)
      throw ConfigError(line_of(&value, source) + ": [" + kind + "." + name +
                        "] gives parameters for '" + name + "', which is not in " + chosen_text +
                        "; " + remedy + " or remove the table (known " + what +
                        "s: " + join(known) + ")");
  }
}

}  // namespace

Schema scene_schema(const toml::table& document, const std::string& source) {
  Schema schema = common_keys();
  const Schema limits = budget_keys();
  schema.insert(schema.end(), limits.begin(), limits.end());
  auto add = [&](const Schema& extra) { schema.insert(schema.end(), extra.begin(), extra.end()); };
  const std::string generator = document.at_path("problem.generator").value_or(std::string{});
  // An unknown generator, integrator or effect is reported by validation,
  // with the choices.
  for (const auto& g : problem_generators())
    if (g.name == generator) add(g.keys());
  refuse_moved_keys(document, source);
  const std::string integrator =
      document.at_path("integrator.name").value_or(std::string{"leapfrog"});
  if (integrator != "leapfrog" &&
      document.at_path("integrator.leapfrog.time_steps").value_or(std::string{}) == "individual")
    throw ConfigError(line_of(document.at_path("integrator.leapfrog.time_steps").node(), source) +
                      ": individual time steps (integrator.leapfrog.time_steps = \"individual\") "
                      "need integrator.name = \"leapfrog\"; " +
                      integrator + " takes one global step for every particle");
  for (const auto& entry : integrator_entries())
    if (entry.name == integrator) add(entry.keys());
  refuse_unchosen_tables(
      document, source, "integrator", "integrator", names_of(integrator_entries()), {integrator},
      "integrator.name = \"" + integrator + "\"", "set integrator.name = \"NAME\"");
  const std::vector<std::string> enabled = raw_string_list(document, "effects.enabled");
  for (const auto& name : enabled)
    for (const auto& entry : effect_entries())
      if (entry.name == name) add(entry.keys());
  refuse_unchosen_tables(document, source, "effects", "effect", names_of(effect_entries()), enabled,
                         "effects.enabled = [" + join(enabled) + "]", "add it there");
  return schema;
}

namespace {

// Where scenes are looked for, in order: the working folder's problems/, the
// installed share/sph/problems beside the running binary (so that an
// installed sph works after the source tree is gone), the source tree's.
std::vector<std::filesystem::path> scene_directories() {
  namespace fs = std::filesystem;
  std::vector<fs::path> dirs{fs::path("problems")};
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back(exe.parent_path().parent_path() / "share" / "sph" / "problems");
  dirs.push_back(fs::path(SPH_SOURCE_DIR) / "problems");
  return dirs;
}

}  // namespace

std::filesystem::path problems_directory() {
  namespace fs = std::filesystem;
  for (const fs::path& dir : scene_directories())
    if (fs::is_directory(dir)) return fs::absolute(dir);
  return fs::path(SPH_SOURCE_DIR) / "problems";
}

std::filesystem::path find_scene_file(const std::string& name_or_path) {
  namespace fs = std::filesystem;
  const fs::path given(name_or_path);
  if (fs::is_regular_file(given)) return given;
  for (const fs::path& dir : scene_directories()) {
    const fs::path candidate = dir / (name_or_path + ".toml");
    if (fs::is_regular_file(candidate)) return candidate;
  }
  std::vector<std::string> names;
  if (fs::is_directory(problems_directory()))
    for (const auto& entry : fs::directory_iterator(problems_directory()))
      if (entry.path().extension() == ".toml") names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  std::string message = "no scene '" + name_or_path +
                        "': not a file, and not a name in problems/ (known: " + join(names) + ")";
  const std::string close = nearest(name_or_path, names);
  if (!close.empty()) message += "; did you mean '" + close + "'?";
  throw ConfigError(message);
}

namespace {

// Writes a default into [section] unless the key is there: the resolved
// scene (dry run, scene.toml, snapshots) then shows the value used. A section
// that is not a table is left for the validation to report.
template <class Value>
void insert_default(toml::table& document, const std::string& section, const std::string& key,
                    const Value& value) {
  if (!document.contains(section)) document.insert(section, toml::table{});
  toml::table* table = document[section].as_table();
  if (table && !table->contains(key)) table->insert(key, value);
}

// A scene that names no kernel.eta gets the kernel's default for its
// dimension. Invalid names or dimensions are left for the validation to
// report.
void fill_default_eta(toml::table& document) {
  if (document.at_path("kernel.eta")) return;
  const std::string kernel = document.at_path("kernel.name").value_or(std::string{"cubic_spline"});
  const std::int64_t dimension = document.at_path("problem.dimension").value_or(std::int64_t{1});
  const auto names = names_of(kernel_entries());
  if (dimension < 1 || dimension > 3 ||
      std::find(names.begin(), names.end(), kernel) == names.end())
    return;
  insert_default(document, "kernel", "eta",
                 Kernel::default_eta(kernel, static_cast<int>(dimension)));
}

// The keys whose default the generator chooses by dimension (the shock
// tube's kernel), filled before fill_default_eta: the eta follows the kernel.
void fill_generator_defaults(toml::table& document) {
  const std::string generator = document.at_path("problem.generator").value_or(std::string{});
  const std::int64_t dimension = document.at_path("problem.dimension").value_or(std::int64_t{1});
  if (dimension < 1 || dimension > 3) return;  // validation says what is wrong
  for (const auto& g : problem_generators())
    if (g.name == generator && g.scene_defaults)
      for (const auto& [path, value] : g.scene_defaults(static_cast<int>(dimension))) {
        const std::size_t dot = path.find('.');
        insert_default(document, path.substr(0, dot), path.substr(dot + 1), value);
      }
}

Scene resolve(toml::table document, const std::string& name, const std::string& source,
              const std::vector<std::string>& overrides) {
  Schema schema = scene_schema(document, source);
  for (const auto& assignment : overrides) {
    apply_override(document, assignment, schema);
    schema = scene_schema(document, source);  // an override may enable an effect
  }
  fill_generator_defaults(document);
  fill_default_eta(document);
  Scene s;
  s.name = name;
  s.source = source;
  // The generator decides which problem.* keys exist: without a valid one,
  // validation would report one of them as unknown instead.
  check_key(document.at_path("problem.generator").node(), schema.front(), source);
  s.config = Config(document, schema, source);
  const Config& c = s.config;
  s.generator = c.string("problem.generator");
  s.problem = &find_generator(s.generator);
  s.dimension = static_cast<int>(c.integer("problem.dimension"));
  s.resolution = c.real("problem.resolution");
  s.jitter = c.real("problem.jitter");
  s.seed = c.integer("problem.seed");
  s.t_end = c.real("time.end");
  s.dt_floor = c.real("time.dt_floor");
  if (!(s.dt_floor < s.t_end))
    throw ConfigError(source + ": time.dt_floor = " + c.to_text("time.dt_floor") +
                      " must be below time.end = " + c.to_text("time.end"));
  s.max_steps = c.integer("time.max_steps");
  s.statistics_every = c.integer("output.statistics_every");
  s.kernel = Kernel::from_name(c.string("kernel.name"), s.dimension);
  s.eta = c.real("kernel.eta");
  s.h_tolerance = c.real("density.tolerance");
  s.h_max_iterations = c.integer("density.max_iterations");
  s.list_skin = c.real("density.list_skin");
  s.formulation = choice_from_name<Formulation>(formulation_names(),
                                                c.string("density.formulation"), "formulation");
  s.rebalance = c.real("parallel.rebalance");
  s.integrator = &find_component(integrator_entries(), c.string("integrator.name"), "integrator");
  s.time_steps = {c.real("integrator.cfl"), c.real("integrator.force_factor")};
  s.fixed_dt = c.real("integrator.fixed_dt");
  s.eos = {
      find_component(equation_of_state_entries(), c.string("eos.name"), "equation of state").kind,
      c.real("eos.gamma"), c.real("eos.sound_speed")};
  if (s.formulation == Formulation::pressure_energy &&
      s.eos.kind != EquationOfState::Kind::ideal_gas)
    throw ConfigError(source +
                      ": density.formulation = \"pressure_energy\" smooths (gamma - 1) m u, the "
                      "pressure of an ideal gas; use eos.name = \"ideal_gas\" or "
                      "density.formulation = \"density_energy\"");
  s.effects.enabled = c.string_list("effects.enabled");
  for (const auto& entry : effect_entries())
    if (std::find(s.effects.enabled.begin(), s.effects.enabled.end(), entry.name) !=
        s.effects.enabled.end())
      entry.read(c, source, s.effects);

  // Output schedule: explicit times, or every interval, always ending at t_end.
  std::vector<double> times = c.real_list("output.times");
  for (std::size_t k = 0; k < times.size(); ++k) {
    if (!(times[k] > 0.0) || times[k] > s.t_end || (k > 0 && times[k] <= times[k - 1])) {
      std::ostringstream out;
      out << source
          << ": output.times must be increasing, positive and at most time.end = " << s.t_end
          << " (entry " << k << " is " << times[k] << ")";
      throw ConfigError(out.str());
    }
  }
  const double every = c.real("output.every");
  // Counted before any is listed: a tiny interval asks for more than fit.
  const double scheduled =
      times.empty() && every > 0.0 ? std::floor(s.t_end / every * (1.0 + 1e-12)) : times.size();
  check_budget(s, scheduled + 2.0);  // the initial snapshot, and one at time.end
  if (times.empty() && every > 0.0) {
    const long count = static_cast<long>(scheduled);
    for (long k = 1; k <= count; ++k) times.push_back(std::min(k * every, s.t_end));
  }
  if (times.empty() || times.back() < s.t_end * (1.0 - 1e-12)) times.push_back(s.t_end);
  times.back() = s.t_end;
  s.output_times = times;
  return s;
}

}  // namespace

Scene load_scene(const std::filesystem::path& path, const std::vector<std::string>& overrides) {
  return resolve(parse_toml_file(path), path.stem().string(), path.string(), overrides);
}

Scene load_scene_text(const std::string& text, const std::string& name,
                      const std::string& source_name, const std::vector<std::string>& overrides) {
  return resolve(parse_toml(text, source_name), name, source_name, overrides);
}

Scene load_stored_scene(const std::string& text, const std::string& name,
                        const std::string& source_name) {
  toml::table document = parse_toml(text, source_name);
  if (toml::table* integrator = document["integrator"].as_table()) {
    const bool arkode = integrator->get_as<std::string>("name") &&
                        integrator->get_as<std::string>("name")->get() == "arkode";
    for (const char* key : {"method", "rtol", "atol", "max_steps"}) {
      toml::node* value = integrator->get(key);
      if (!value) continue;
      if (arkode) {
        if (!integrator->contains("arkode")) integrator->insert("arkode", toml::table{});
        toml::table* own = (*integrator)["arkode"].as_table();
        if (own && !own->contains(key)) value->visit([&](auto&& v) { own->insert(key, v); });
      }
      integrator->erase(key);
    }
  }
  return resolve(std::move(document), name, source_name, {});
}

}  // namespace sph
