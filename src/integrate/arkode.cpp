#include "sph/arkode.hpp"

#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <limits>
#include <new>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include "sph/json.hpp"
#include "sph/registry.hpp"
#include "sph/scene.hpp"

namespace sph {

namespace {

// RAII for the three SUNDIALS objects. Members are declared context first so
// that they are destroyed in reverse: integrator memory, vectors, context.
struct ContextFree {
  void operator()(SUNContext context) const { SUNContext_Free(&context); }
};
struct VectorFree {
  void operator()(N_Vector vector) const { N_VDestroy(vector); }
};
struct MemoryFree {
  void operator()(void* memory) const { ERKStepFree(&memory); }
};
using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextFree>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorFree>;
using MemoryPtr = std::unique_ptr<void, MemoryFree>;

struct MethodEntry {
  ArkodeMethod method;
  ARKODE_ERKTableID table;
};

const std::vector<MethodEntry>& method_table() {
  static const std::vector<MethodEntry> table{
      {{"heun_euler_2", "ARKODE_HEUN_EULER_2_1_2", 2}, ARKODE_HEUN_EULER_2_1_2},
      {{"bogacki_shampine_3", "ARKODE_BOGACKI_SHAMPINE_4_2_3", 3}, ARKODE_BOGACKI_SHAMPINE_4_2_3},
      {{"zonneveld_4", "ARKODE_ZONNEVELD_5_3_4", 4}, ARKODE_ZONNEVELD_5_3_4},
      {{"dormand_prince_5", "ARKODE_DORMAND_PRINCE_7_4_5", 5}, ARKODE_DORMAND_PRINCE_7_4_5},
  };
  return table;
}

const MethodEntry& find_entry(const std::string& name) {
  for (const MethodEntry& e : method_table())
    if (e.method.name == name) return e;
  std::string known;
  for (const MethodEntry& e : method_table()) known += (known.empty() ? "" : ", ") + e.method.name;
  throw std::invalid_argument("unknown ARKODE method '" + name + "'; known: " + known);
}

// ARKODE multiplies the stability hook's step by this fraction (it must be
// below 1); the hook divides by it, so the bound is exactly the CFL step.
constexpr double kCflFraction = 0.5;

std::string flag_name(long flag) {
  char* name = ERKStepGetReturnFlagName(flag);  // malloc'ed by ARKODE
  std::string out = name ? name : "ARK_UNRECOGNIZED_ERROR";
  std::free(name);
  return out;
}

// What a failure means for an SPH run, and what to try.
std::string explain(int flag) {
  switch (flag) {
    case ARK_TOO_MUCH_WORK:
      return "integrator.arkode.max_steps steps were taken in this output interval without "
             "reaching its "
             "end. Raise integrator.arkode.max_steps, loosen integrator.arkode.rtol / "
             "integrator.arkode.atol, or check "
             "whether the step is collapsing (a CFL-limited step shrinks when particles approach "
             "each other or the sound speed grows)";
    case ARK_TOO_MUCH_ACC:
      return "the requested accuracy is finer than double precision can resolve at this state. "
             "Loosen integrator.arkode.rtol or raise integrator.arkode.atol";
    case ARK_ERR_FAILURE:
      return "the local error test failed repeatedly, or with the smallest step ARKODE allows: "
             "the solution is not smooth here (a shock or contact without enough artificial "
             "viscosity/conductivity) or the state is becoming non-physical. Enable "
             "artificial_viscosity, loosen integrator.arkode.rtol, or use integrator.name = "
             "\"leapfrog\"";
    case ARK_CONV_FAILURE:
      return "a nonlinear solver did not converge (not expected for an explicit method); report "
             "this with the scene";
    case ARK_RHSFUNC_FAIL:
    case ARK_FIRST_RHSFUNC_ERR:
    case ARK_REPTD_RHSFUNC_ERR:
    case ARK_UNREC_RHSFUNC_ERR:
      return "the right-hand side (density, forces) could not be evaluated at a state ARKODE "
             "tried; lower integrator.cfl or tighten integrator.arkode.rtol so that stages stay "
             "closer "
             "to the last good state";
    case ARK_TOO_CLOSE:
      return "the stop time is too close to the current time to take a step (round-off level); "
             "space the output times further apart";
    case ARK_ILL_INPUT:
      return "ARKODE rejected an input value; see its message";
    case ARK_MEM_FAIL:
      return "out of memory";
    case ARK_VECTOROP_ERR:
      return "a vector operation failed";
    default:
      return "see ARKODE's message";
  }
}

}  // namespace

const std::vector<ArkodeMethod>& arkode_methods() {
  static const std::vector<ArkodeMethod> methods = [] {
    std::vector<ArkodeMethod> out;
    for (const MethodEntry& e : method_table()) out.push_back(e.method);
    return out;
  }();
  return methods;
}

const ArkodeMethod& find_arkode_method(const std::string& name) {
  return find_entry(name).method;
}

template <int D>
struct Arkode<D>::Solver {
  Solver(RightHandSide<D>& rhs_in, TimeStepSettings steps_in) : rhs(rhs_in), steps(steps_in) {}

  RightHandSide<D>& rhs;
  TimeStepSettings steps;
  Particles<D>* particles = nullptr;  // what the callbacks unpack into
  Eigen::Index n = 0;

  ContextPtr context;
  VectorPtr y, abstol;
  MemoryPtr memory;

  // The particles hold the evaluation at `evaluated` while `evaluated_valid`.
  Eigen::VectorXd evaluated;
  bool evaluated_valid = false;

  std::exception_ptr error;  // thrown in a callback; rethrown after ERKStepEvolve
  std::string message;       // ARKODE's message for the last error
  double t_returned = 0.0;   // the time step() last returned (or initialise's)
  double direction = 0.0;    // +1 or -1 once stepping has started
  long interval_steps = 0;   // steps toward the current t_stop
  double interval_stop = std::numeric_limits<double>::quiet_NaN();
  double initial_step = 0.0;  // the CFL step at the initial state (0: ARKODE's estimate)
  std::int64_t evaluations_at_start = 0;

  Eigen::Index size() const { return (2 * D + 1) * n; }
  double* data() { return N_VGetArrayPointer(y.get()); }

  void pack(const Particles<D>& p, double* out) const {
    Eigen::Map<VecArray<D>>(out, D, n) = p.position;
    Eigen::Map<VecArray<D>>(out + D * n, D, n) = p.velocity;
    Eigen::Map<Eigen::VectorXd>(out + 2 * D * n, n) = p.internal_energy;
  }

  // Copies the state y into the particles (positions wrapped into the box)
  // and evaluates there, unless the particles already hold that evaluation.
  void evaluate_at(const double* state) {
    const Eigen::Map<const Eigen::VectorXd> y_state(state, size());
    if (evaluated_valid && y_state == evaluated) return;
    evaluated_valid = false;
    Particles<D>& p = *particles;
    p.position = Eigen::Map<const VecArray<D>>(state, D, n);  // wrapped by the evaluation
    p.velocity = Eigen::Map<const VecArray<D>>(state + D * n, D, n);
    p.internal_energy = Eigen::Map<const Eigen::VectorXd>(state + 2 * D * n, n);
    rhs.evaluate(p);
    evaluated = y_state;
    evaluated_valid = true;
  }

  // y' = [v, a, du/dt]. Exceptions must not cross into C: they are stored,
  // and -1 (unrecoverable) makes ERKStepEvolve return.
  static int rhs_callback(realtype /*t*/, N_Vector y_in, N_Vector ydot, void* data) noexcept {
    auto* s = static_cast<Solver*>(data);
    try {
      const double* state = N_VGetArrayPointer(y_in);
      double* rate = N_VGetArrayPointer(ydot);
      s->evaluate_at(state);
      const Particles<D>& p = *s->particles;
      const Eigen::Index n = s->n;
      Eigen::Map<VecArray<D>>(rate, D, n) = Eigen::Map<const VecArray<D>>(state + D * n, D, n);
      Eigen::Map<VecArray<D>>(rate + D * n, D, n) = p.acceleration;
      Eigen::Map<Eigen::VectorXd>(rate + 2 * D * n, n) = p.du_dt;
      return 0;
    } catch (...) {
      s->error = std::current_exception();
      return -1;
    }
  }

  // The largest stable step from state y: the CFL and force criteria there.
  // ARKODE calls this with the step's result before its error test, so y may
  // be a step about to be rejected; a state that cannot be evaluated gets no
  // limit (zero) rather than ending the run. If the step is accepted anyway,
  // ARKODE's next call of the right-hand side at y reports the failure.
  static int stability_callback(N_Vector y_in, realtype /*t*/, realtype* hstab,
                                void* data) noexcept {
    auto* s = static_cast<Solver*>(data);
    *hstab = 0.0;
    try {
      s->evaluate_at(N_VGetArrayPointer(y_in));
      const double dt = global_time_step(*s->particles, s->steps);
      if (std::isfinite(dt) && dt > 0.0) *hstab = dt / kCflFraction;
      return 0;
    } catch (const std::bad_alloc&) {
      s->error = std::current_exception();
      return -1;
    } catch (...) {
      return 0;
    }
  }

  static void error_callback(int code, const char* /*module*/, const char* function, char* msg,
                             void* data) noexcept {
    auto* s = static_cast<Solver*>(data);
    try {
      std::string text = std::string(function ? function : "ARKODE") + ": " + (msg ? msg : "");
      if (code == ARK_WARNING)
        std::cerr << "ARKODE warning: " << text << "\n";
      else
        s->message = std::move(text);
    } catch (...) {
    }
  }
};

namespace {

// Setup calls: a failure here is a bug or a bad setting, reported with the
// call that failed.
void check(int flag, const char* call, const std::string& message = {}) {
  if (flag == ARK_SUCCESS) return;
  throw StateError(std::string("ARKODE ") + call + " failed with " + flag_name(flag) + " (" +
                   explain(flag) + ")" + (message.empty() ? "" : ": " + message));
}

double positive_or_one(double x) {
  return std::isfinite(x) && x > 0.0 ? x : 1.0;
}

}  // namespace

template <int D>
Arkode<D>::Arkode(RightHandSide<D>& rhs, ArkodeSettings settings)
    : Integrator<D>(rhs), settings_(std::move(settings)) {
  find_entry(settings_.method);
  if (!(settings_.rtol > 0.0))
    throw std::invalid_argument("ARKODE rtol must be positive, not " +
                                std::to_string(settings_.rtol));
  if (!(settings_.atol >= 0.0))
    throw std::invalid_argument("ARKODE atol must not be negative, not " +
                                std::to_string(settings_.atol));
  if (settings_.max_steps < 1) throw std::invalid_argument("ARKODE max_steps must be at least 1");
  if (!(settings_.fixed_dt >= 0.0))
    throw std::invalid_argument("ARKODE fixed_dt must not be negative");
}

template <int D>
Arkode<D>::~Arkode() = default;

template <int D>
void Arkode<D>::initialise(Particles<D>& p, double time) {
  solver_.reset();  // frees the previous integrator, if any
  auto solver = std::make_unique<Solver>(rhs_, settings_.steps);
  Solver& s = *solver;
  s.particles = &p;
  s.n = p.size();
  s.t_returned = time;
  s.evaluations_at_start = rhs_.evaluations();
  steps_ = 0;
  last_dt_ = min_dt_ = max_dt_ = 0.0;

  SUNContext context = nullptr;
  check(SUNContext_Create(nullptr, &context), "SUNContext_Create");
  s.context.reset(context);
  s.y.reset(N_VNew_Serial(static_cast<sunindextype>(s.size()), context));
  s.abstol.reset(N_VNew_Serial(static_cast<sunindextype>(s.size()), context));
  if (!s.y || !s.abstol) check(ARK_MEM_FAIL, "N_VNew_Serial");

  s.pack(p, s.data());
  // Evaluating here fills the particles' fields (for the tolerance scales and
  // the first step) and answers ARKODE's first call, at y0.
  s.evaluate_at(s.data());

  // Per-component absolute tolerances (see arkode.hpp).
  const Vec<D> box = rhs_.domain().size();
  const double n = static_cast<double>(std::max<Eigen::Index>(s.n, 1));
  const double spacing = positive_or_one(std::pow(box.prod() / n, 1.0 / D));
  double speed = 0.0;
  for (Eigen::Index i = 0; i < s.n; ++i)
    speed = std::max({speed, p.velocity.col(i).norm(), p.sound_speed[i]});
  speed = positive_or_one(speed);
  const double energy = positive_or_one(s.n > 0 ? p.internal_energy.mean() : 0.0);
  double* atol = N_VGetArrayPointer(s.abstol.get());
  Eigen::Map<Eigen::VectorXd>(atol, D * s.n).setConstant(settings_.atol * spacing);
  Eigen::Map<Eigen::VectorXd>(atol + D * s.n, D * s.n).setConstant(settings_.atol * speed);
  Eigen::Map<Eigen::VectorXd>(atol + 2 * D * s.n, s.n).setConstant(settings_.atol * energy);

  s.memory.reset(ERKStepCreate(&Solver::rhs_callback, time, s.y.get(), context));
  if (!s.memory) check(ARK_MEM_FAIL, "ERKStepCreate");
  void* memory = s.memory.get();
  check(ERKStepSetUserData(memory, &s), "ERKStepSetUserData");
  check(ERKStepSetErrHandlerFn(memory, &Solver::error_callback, &s), "ERKStepSetErrHandlerFn");
  check(ERKStepSetTableNum(memory, find_entry(settings_.method).table), "ERKStepSetTableNum",
        s.message);
  check(ERKStepSVtolerances(memory, settings_.rtol, s.abstol.get()), "ERKStepSVtolerances",
        s.message);
  // Per call; with one step per call it never trips (see step()), but it
  // states the limit to ARKODE all the same.
  check(ERKStepSetMaxNumSteps(memory, settings_.max_steps), "ERKStepSetMaxNumSteps", s.message);
  if (settings_.fixed_dt <= 0.0) {
    check(ERKStepSetStabilityFn(memory, &Solver::stability_callback, &s), "ERKStepSetStabilityFn");
    check(ERKStepSetCFLFraction(memory, kCflFraction), "ERKStepSetCFLFraction", s.message);
    // The first step is tried at the CFL step; the error test cuts it if the
    // tolerance needs less. ARKODE's own estimate would not see the CFL
    // bound, and from a discontinuity (a shock tube, a blast) it starts with
    // steps of 1e-13 that the driver takes for a collapse (time.dt_floor).
    const double dt = global_time_step(p, settings_.steps);
    if (std::isfinite(dt) && dt > 0.0) s.initial_step = dt;
  }
  solver_ = std::move(solver);
}

template <int D>
StepTaken Arkode<D>::advance(Particles<D>& p, double time, double t_stop) {
  if (!solver_) throw std::logic_error("Arkode::step called before initialise");
  Solver& s = *solver_;
  if (time != s.t_returned) {
    std::ostringstream out;
    out.precision(17);
    out << "Arkode::step called at time " << time << " but ARKODE's state is at time "
        << s.t_returned << "; call initialise() after changing the time or the state";
    throw std::invalid_argument(out.str());
  }
  if (t_stop == time) return {time, 0.0, false};
  if (&p != s.particles) {
    s.particles = &p;
    s.evaluated_valid = false;
  }
  void* memory = s.memory.get();
  const double direction = t_stop > time ? 1.0 : -1.0;
  if (s.direction == 0.0) {
    // A first step against the direction of integration is an input error
    // to ARKODE, so these wait for the first t_stop.
    s.direction = direction;
    if (settings_.fixed_dt > 0.0)
      check(ERKStepSetFixedStep(memory, direction * settings_.fixed_dt), "ERKStepSetFixedStep",
            s.message);
    else if (s.initial_step > 0.0)
      check(ERKStepSetInitStep(memory, direction * s.initial_step), "ERKStepSetInitStep",
            s.message);
  } else if (direction != s.direction) {
    throw std::invalid_argument(
        "Arkode::step: the direction of integration changed; call initialise() to reverse it");
  }

  if (t_stop != s.interval_stop) {
    s.interval_stop = t_stop;
    s.interval_steps = 0;
  }
  if (s.interval_steps >= settings_.max_steps) {
    std::ostringstream out;
    out.precision(10);
    out << settings_.max_steps << " steps taken toward the output time " << t_stop;
    s.message = out.str();
    fail(ARK_TOO_MUCH_WORK, time);
  }
  // Set every call: ARKODE forgets the stop time once it has reached it.
  check(ERKStepSetStopTime(memory, t_stop), "ERKStepSetStopTime", s.message);

  s.error = nullptr;
  s.message.clear();
  double t_reached = time;
  const int flag = ERKStepEvolve(memory, t_stop, s.y.get(), &t_reached, ARK_ONE_STEP);
  if (flag < 0) {
    // y still holds the last good state: leave the particles there, for the
    // driver's diagnostic snapshot, if it can still be evaluated.
    std::exception_ptr error = s.error;
    try {
      s.evaluate_at(s.data());
    } catch (...) {
    }
    if (error) std::rethrow_exception(error);
    fail(flag, time);
  }

  ++s.interval_steps;
  ++steps_;
  double h_last = 0.0;
  check(ERKStepGetLastStep(memory, &h_last), "ERKStepGetLastStep", s.message);
  const double taken = std::abs(h_last);
  last_dt_ = taken;
  min_dt_ = steps_ == 1 ? taken : std::min(min_dt_, taken);
  max_dt_ = std::max(max_dt_, taken);

  // The particles' derived fields must be those of the returned state. At an
  // output time ARKODE returns y interpolated to t_stop, which then needs
  // its own evaluation; otherwise the last evaluation was at this y.
  s.evaluate_at(s.data());
  s.t_returned = t_reached;
  return {t_reached, t_reached - time};
}

template <int D>
void Arkode<D>::after_effects_advanced() {
  // The effects' state (α_i) enters the right-hand side: the evaluation the
  // particles hold is no longer that of y.
  if (solver_) solver_->evaluated_valid = false;
}

template <int D>
std::vector<std::pair<std::string, std::string>> Arkode<D>::settings() const {
  return {{"method", json_string(settings_.method)},
          {"rtol", json_number(settings_.rtol)},
          {"atol", json_number(settings_.atol)},
          {"max_steps", json_number(static_cast<double>(settings_.max_steps))},
          {"cfl", json_number(settings_.steps.cfl)},
          {"force_factor", json_number(settings_.steps.force_factor)},
          {"fixed_dt", json_number(settings_.fixed_dt)}};
}

template <int D>
void Arkode<D>::fail(int flag, double time) const {
  std::ostringstream out;
  out.precision(10);
  out << "ARKODE ERKStep (" << settings_.method << ", rtol " << settings_.rtol
      << ") failed at time " << time << " after " << steps_ << " steps: " << flag_name(flag) << ": "
      << explain(flag);
  if (solver_ && !solver_->message.empty()) out << " [" << solver_->message << "]";
  throw StateError(out.str());
}

template <int D>
std::vector<std::pair<std::string, double>> Arkode<D>::counters() const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  void* memory = solver_ ? solver_->memory.get() : nullptr;
  // A counter ARKODE cannot report is NaN (written as null in summary.json).
  auto get = [&](int (*getter)(void*, long*)) {
    long value = 0;
    return memory && getter(memory, &value) == ARK_SUCCESS ? static_cast<double>(value) : nan;
  };
  const double sph_evaluations =
      solver_ ? static_cast<double>(rhs_.evaluations() - solver_->evaluations_at_start) : 0.0;
  return {{"steps", get(&ERKStepGetNumSteps)},
          {"step_attempts", get(&ERKStepGetNumStepAttempts)},
          {"rhs_evaluations", get(&ERKStepGetNumRhsEvals)},
          {"sph_evaluations", sph_evaluations},
          {"error_test_failures", get(&ERKStepGetNumErrTestFails)},
          {"accuracy_limited_steps", get(&ERKStepGetNumAccSteps)},
          {"stability_limited_steps", get(&ERKStepGetNumExpSteps)},
          {"min_step", min_dt_},
          {"max_step", max_dt_}};
}

template class Arkode<1>;
template class Arkode<2>;
template class Arkode<3>;

namespace {

std::vector<std::string> method_names() {
  std::vector<std::string> names;
  for (const auto& m : arkode_methods()) names.push_back(m.name);
  return names;
}

Schema arkode_keys() {
  return {
      string_key("integrator.arkode.method", "bogacki_shampine_3", "explicit Butcher table",
                 method_names()),
      real_key("integrator.arkode.rtol", 1e-4, "relative tolerance", 0.0, 1.0, true),
      real_key("integrator.arkode.atol", 1e-8,
               "absolute tolerance, scaled per component (see README)", 0.0, 1.0, true),
      integer_key("integrator.arkode.max_steps", 100000, "steps allowed per output interval", 1),
  };
}

template <int D>
std::unique_ptr<Integrator<D>> make_arkode(const Scene& scene, RightHandSide<D>& rhs) {
  const Config& c = scene.config;
  ArkodeSettings settings;
  settings.method = c.string("integrator.arkode.method");
  settings.rtol = c.real("integrator.arkode.rtol");
  settings.atol = c.real("integrator.arkode.atol");
  settings.max_steps = c.integer("integrator.arkode.max_steps");
  settings.steps = scene.time_steps;
  settings.fixed_dt = scene.fixed_dt;
  return std::make_unique<Arkode<D>>(rhs, settings);
}

}  // namespace

IntegratorEntry arkode_entry() {
  return {"arkode",        "SUNDIALS ARKODE ERKStep: explicit Runge-Kutta with error control",
          &arkode_keys,    1.5,
          &make_arkode<1>, &make_arkode<2>,
          &make_arkode<3>};
}

}  // namespace sph
