// Benchmarks of the pair loops on 3D periodic lattices (cubic spline,
// eta = 1.2: about 58 neighbours within H h):
//
//   BM_CellListBuild/N/threads        CellList::build
//   BM_DensityPass<false>/N/threads   compute_density from converged h (the
//                                     steady state of a run: h is restored
//                                     before every iteration)
//   BM_DensityPass<true>/N/threads    the same with kept candidate lists
//                                     (GatherCache), all of them reused
//   BM_SymmetricNeighbours/N/threads  build_symmetric_neighbours
//   BM_SymmetricFromGathered/N/threads  symmetric_from_gathered (the list
//                                     RightHandSide uses) from the density
//                                     pass's gather lists
//   BM_Forces<...>/N/threads          compute_forces alone, after one full
//                                     RightHandSide::evaluate fills the fields
//                                     (switched_conductivity: the Sod scenes'
//                                     pass, with the switch's lap u summed)
//   BM_Gradients/N/threads            compute_velocity_gradients (∇·v, |∇×v|,
//                                     ∇²u) alone, on the same list
//
// N is the lattice points per axis. Rates are per wall-clock second
// (UseRealTime): the loops are OpenMP-parallel.

#include <benchmark/benchmark.h>
#include <omp.h>

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <random>

#include "../tests/support/reference_neighbours.hpp"
#include "sph/density.hpp"
#include "sph/domain.hpp"
#include "sph/effects.hpp"
#include "sph/eos.hpp"
#include "sph/hydro.hpp"
#include "sph/kernel.hpp"
#include "sph/neighbours.hpp"
#include "sph/particles.hpp"
#include "sph/problems.hpp"
#include "sph/right_hand_side.hpp"

namespace {

using namespace sph;

constexpr double kEta = 1.2;

struct Lattice {
  Domain<3> domain;  // unit periodic box
  Kernel kernel = Kernel::from_name("cubic_spline", 3);
  Particles<3> particles;  // converged h, rho, omega
  ScalarArray converged_h;
};

// One lattice per size, built and converged once for all cases.
const Lattice& lattice(int per_axis) {
  static std::map<int, std::unique_ptr<Lattice>> cache;
  auto& slot = cache[per_axis];
  if (!slot) {
    slot = std::make_unique<Lattice>();
    const Eigen::Index n = Eigen::Index(per_axis) * per_axis * per_axis;
    Particles<3>& p = slot->particles;
    p.resize(n);
    p.position =
        regular_lattice<3>(Vec<3>::Zero(), Vec<3>::Ones(), Eigen::Vector3i::Constant(per_axis));
    p.mass.setConstant(1.0 / static_cast<double>(n));
    for (Eigen::Index i = 0; i < n; ++i) p.id[i] = i;
    p.internal_energy.setOnes();
    p.smoothing_length.setConstant(kEta / per_axis);
    CellList<3> cells;
    compute_density(p, slot->domain, slot->kernel, DensitySettings{}, cells);
    slot->converged_h = p.smoothing_length;
  }
  return *slot;
}

double elapsed_ns(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - since).count();
}

void set_threads(benchmark::State& state) {
  omp_set_num_threads(static_cast<int>(state.range(1)));
}

void per_particle_counters(benchmark::State& state, Eigen::Index n, double total_ns) {
  const double items = static_cast<double>(n) * static_cast<double>(state.iterations());
  state.counters["ns/particle"] = total_ns / items;
  state.counters["particles/s"] = benchmark::Counter(items, benchmark::Counter::kIsRate);
}

void BM_CellListBuild(benchmark::State& state) {
  set_threads(state);
  const Lattice& l = lattice(static_cast<int>(state.range(0)));
  const Particles<3>& p = l.particles;
  const double min_cell = l.kernel.support() * p.smoothing_length.maxCoeff();
  CellList<3> cells;
  cells.build(p.position, l.domain, min_cell);  // steady state: the arrays are allocated
  double total_ns = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    cells.build(p.position, l.domain, min_cell);
    total_ns += elapsed_ns(start);
    benchmark::DoNotOptimize(cells.order().data());
  }
  per_particle_counters(state, p.size(), total_ns);
}

// With kept = true the pass keeps candidate lists (density.list_skin = 0.15,
// the scenes' default) and reuses them: the particles stand still, so after
// the untimed first pass every pass reuses every list.
template <bool kept>
void BM_DensityPass(benchmark::State& state) {
  set_threads(state);
  const Lattice& l = lattice(static_cast<int>(state.range(0)));
  Particles<3> p = l.particles;
  CellList<3> cells;
  DensitySettings settings;
  GatherCache<3> cache;
  GatherCache<3>* use = nullptr;
  if constexpr (kept) {
    settings.list_skin = 0.15;
    use = &cache;
    compute_density(p, l.domain, l.kernel, settings, cells, nullptr, nullptr, use);
  }
  std::int64_t evaluations = 0, iterations = 0;
  double total_ns = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    p.smoothing_length = l.converged_h;  // steady state: start from the converged h
    state.ResumeTiming();
    const auto start = std::chrono::steady_clock::now();
    const DensityStatistics stats =
        compute_density(p, l.domain, l.kernel, settings, cells, nullptr, nullptr, use);
    total_ns += elapsed_ns(start);
    evaluations += stats.kernel_evaluations;
    iterations += stats.iterations;
  }
  per_particle_counters(state, p.size(), total_ns);
  state.counters["interactions/s"] =
      benchmark::Counter(static_cast<double>(evaluations), benchmark::Counter::kIsRate);
  state.counters["ns/eval"] = total_ns / static_cast<double>(evaluations);
  // Per neighbour within H h (what the other passes' ns/pair count): the
  // search visits and the kernel evaluates a few more, out to 1.05 H h.
  NeighbourList gathered;
  Particles<3> q = l.particles;
  compute_density(q, l.domain, l.kernel, DensitySettings{}, cells, &gathered);
  state.counters["ns/neighbour"] =
      total_ns / (static_cast<double>(gathered.total()) * state.iterations());
  state.counters["evals/iteration"] =
      static_cast<double>(evaluations) / static_cast<double>(iterations);  // per h iteration
  state.counters["h_iters/particle"] =
      static_cast<double>(iterations) / (static_cast<double>(p.size()) * state.iterations());
}

void BM_SymmetricNeighbours(benchmark::State& state) {
  set_threads(state);
  const Lattice& l = lattice(static_cast<int>(state.range(0)));
  const Particles<3>& p = l.particles;
  CellList<3> cells;
  cells.build(p.position, l.domain, l.kernel.support() * p.smoothing_length.maxCoeff());
  NeighbourList list;
  double total_ns = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    build_symmetric_neighbours(cells, p.position, p.smoothing_length, l.kernel.support(), l.domain,
                               list);
    total_ns += elapsed_ns(start);
  }
  per_particle_counters(state, p.size(), total_ns);
  state.counters["neighbours/particle"] =
      static_cast<double>(list.total()) / static_cast<double>(p.size());
}

// The force pass's list as RightHandSide builds it: from the density pass's
// gather lists, without a search.
void BM_SymmetricFromGathered(benchmark::State& state) {
  set_threads(state);
  const Lattice& l = lattice(static_cast<int>(state.range(0)));
  Particles<3> p = l.particles;
  CellList<3> cells;
  NeighbourList gathered, list;
  compute_density(p, l.domain, l.kernel, DensitySettings{}, cells, &gathered);
  double total_ns = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    symmetric_from_gathered(gathered, list);
    total_ns += elapsed_ns(start);
  }
  per_particle_counters(state, p.size(), total_ns);
  state.counters["neighbours/particle"] =
      static_cast<double>(list.total()) / static_cast<double>(p.size());
}

// Times pass() once per iteration; counters per particle and per pair of
// the symmetric list the pass runs over.
template <class Pass>
void time_pair_pass(benchmark::State& state, Eigen::Index n, const NeighbourList& neighbours,
                    Pass&& pass) {
  double total_ns = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    pass();
    total_ns += elapsed_ns(start);
  }
  per_particle_counters(state, n, total_ns);
  const double pairs = static_cast<double>(neighbours.total()) * state.iterations();
  state.counters["ns/pair"] = total_ns / pairs;
  state.counters["pairs/s"] = benchmark::Counter(pairs, benchmark::Counter::kIsRate);
}

// switched_conductivity: the Sod scenes' force pass, constant alpha with the
// price_2008 conductivity switch, summing the switch's lap u as it goes.
enum class ForceEffects { none, viscosity, viscosity_conductivity, switched_conductivity };

template <ForceEffects E>
void BM_Forces(benchmark::State& state) {
  set_threads(state);
  const Lattice& l = lattice(static_cast<int>(state.range(0)));
  Particles<3> p = l.particles;
  // Small random velocities and energies: the viscosity and conductivity
  // terms see approaching pairs and energy differences.
  std::mt19937_64 random(1);
  std::uniform_real_distribution<double> noise(-0.1, 0.1);
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    for (int k = 0; k < 3; ++k) p.velocity(k, i) = noise(random);
    p.internal_energy[i] = 1.0 + noise(random);
  }
  EffectSettings effects;
  if (E != ForceEffects::none) effects.viscosity = ViscositySettings{};
  if (E == ForceEffects::viscosity_conductivity) effects.conductivity = ConductivitySettings{};
  if (E == ForceEffects::switched_conductivity) {
    effects.conductivity = ConductivitySettings{};
    effects.conductivity->switch_kind = ConductivitySwitch::price_2008;
  }
  RightHandSide<3> rhs(l.domain, l.kernel, DensitySettings{}, EquationOfState{}, effects);
  rhs.evaluate(p);  // density, EOS, neighbours, forces: fills every field
  // The pair terms as the right-hand side prepares them each pass (constant
  // alpha; alpha_u constant, or per particle with the switch).
  EffectSet<3> set(effects);
  const PairTermSet<3> terms = set.pair_terms(p);
  const double beta = effects.viscosity ? effects.viscosity->beta : 2.0;
  const NeighbourList& neighbours = rhs.neighbours();
  time_pair_pass(state, p.size(), neighbours, [&] {
    compute_forces(p, l.domain, l.kernel, neighbours, beta, terms, nullptr, nullptr,
                   E == ForceEffects::switched_conductivity);
    benchmark::DoNotOptimize(p.acceleration.data());
  });
}

// The velocity-gradient pass (∇·v, |∇×v|, and the Cullen & Dehnen shear and
// ∇²u when a switch asks for them) alone, on the force pass's list.
void BM_Gradients(benchmark::State& state) {
  set_threads(state);
  const Lattice& l = lattice(static_cast<int>(state.range(0)));
  Particles<3> p = l.particles;
  std::mt19937_64 random(2);
  std::uniform_real_distribution<double> noise(-0.1, 0.1);
  for (Eigen::Index i = 0; i < p.size(); ++i)
    for (int k = 0; k < 3; ++k) p.velocity(k, i) = noise(random);
  RightHandSide<3> rhs(l.domain, l.kernel, DensitySettings{}, EquationOfState{}, EffectSettings{});
  rhs.evaluate(p);
  GradientRequest request;
  request.velocity_gradients = true;
  request.energy_laplacian = true;
  const NeighbourList& neighbours = rhs.neighbours();
  time_pair_pass(state, p.size(), neighbours, [&] {
    compute_velocity_gradients(p, l.domain, l.kernel, neighbours, request);
    benchmark::DoNotOptimize(p.velocity_divergence.data());
  });
}

// Lattice sizes × thread counts; 128³ (2.1 M particles) runs two iterations.
void small_and_medium(benchmark::internal::Benchmark* b) {
  for (int n : {32, 64})
    for (int threads : {1, 2}) b->Args({n, threads});
  b->ArgNames({"N", "threads"})->UseRealTime()->Unit(benchmark::kMillisecond);
}
void large(benchmark::internal::Benchmark* b) {
  for (int threads : {1, 2}) b->Args({128, threads});
  b->ArgNames({"N", "threads"})->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(2);
}

BENCHMARK(BM_CellListBuild)->Apply(small_and_medium);
BENCHMARK(BM_CellListBuild)->Apply(large);
BENCHMARK_TEMPLATE(BM_DensityPass, false)->Apply(small_and_medium);
BENCHMARK_TEMPLATE(BM_DensityPass, false)->Apply(large);
BENCHMARK_TEMPLATE(BM_DensityPass, true)->Apply(small_and_medium);
BENCHMARK_TEMPLATE(BM_DensityPass, true)->Apply(large);
BENCHMARK(BM_SymmetricNeighbours)->Apply(small_and_medium);
BENCHMARK(BM_SymmetricFromGathered)->Apply(small_and_medium);
BENCHMARK(BM_SymmetricFromGathered)->Apply(large);
BENCHMARK_TEMPLATE(BM_Forces, ForceEffects::none)->Apply(small_and_medium);
BENCHMARK_TEMPLATE(BM_Forces, ForceEffects::none)->Apply(large);
BENCHMARK_TEMPLATE(BM_Forces, ForceEffects::viscosity)->Apply(small_and_medium);
BENCHMARK_TEMPLATE(BM_Forces, ForceEffects::viscosity)->Apply(large);
BENCHMARK_TEMPLATE(BM_Forces, ForceEffects::viscosity_conductivity)->Apply(small_and_medium);
BENCHMARK_TEMPLATE(BM_Forces, ForceEffects::viscosity_conductivity)->Apply(large);
BENCHMARK_TEMPLATE(BM_Forces, ForceEffects::switched_conductivity)->Apply(small_and_medium);
BENCHMARK_TEMPLATE(BM_Forces, ForceEffects::switched_conductivity)->Apply(large);
BENCHMARK(BM_Gradients)->Apply(small_and_medium);
BENCHMARK(BM_Gradients)->Apply(large);

}  // namespace

BENCHMARK_MAIN();
