#include "sph/budget.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "sph/problems.hpp"
#include "sph/registry.hpp"
#include "sph/scene.hpp"

namespace sph {

namespace {

// Measured peak resident memory per particle (GNU time, %M, which includes
// the in-memory snapshot image) of leapfrog runs: 1D Sod at 1.1e5 and 1.1e6 particles gave 0.55 KB
// per particle, 3D Sedov at 32^3 and 64^3 1.21 KB; an integrator that keeps more copies of
// the state says how much more (IntegratorEntry::memory_factor). The base covers the program
// and its libraries (60 MB at 32^3).
double leapfrog_bytes_per_particle(int dimension) {
  return 220.0 + 330.0 * dimension;
}
constexpr double kBaseBytes = 64e6;

// A snapshot stores 3 vectors (N x 3) and 10 scalars per particle, and about
// 16 KB of metadata (a 450-particle Sod snapshot is 87,908 bytes).
double snapshot_bytes(double particles) {
  return 160.0 * particles + 16384.0;
}

std::string figure(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", x);
  return text;
}

std::string gigabytes(double bytes) {
  return figure(bytes / 1e9) + " GB";
}

}  // namespace

Schema budget_keys() {
  return {
      integer_key("limits.max_particles", 20000000,
                  "a scene that would make more particles is refused before it starts", 1),
      integer_key("limits.max_snapshots", 10000, "a schedule asking for more snapshots is refused",
                  1),
      real_key("limits.max_output_gb", 100.0,
               "a run whose snapshots would take more gigabytes is refused", 0.0, 1e6, true),
  };
}

double machine_memory_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : INFINITY;
}

Budget estimate_budget(const Scene& scene, double snapshots) {
  Budget b;
  b.particles = scene.problem->particle_estimate(scene);
  b.memory_bytes = kBaseBytes + b.particles * leapfrog_bytes_per_particle(scene.dimension) *
                                    (scene.integrator ? scene.integrator->memory_factor : 1.0);
  b.snapshots = snapshots;
  b.output_bytes = snapshots * snapshot_bytes(b.particles);
  return b;
}

void check_budget(const Scene& scene, double snapshots) {
  const Config& c = scene.config;
  const double max_snapshots = static_cast<double>(c.integer("limits.max_snapshots"));
  if (snapshots > max_snapshots)
    throw ConfigError(scene.source +
                      ": the output schedule (output.every = " + figure(c.real("output.every")) +
                      ", time.end = " + figure(scene.t_end) + ") asks for " + figure(snapshots) +
                      " snapshots, more than limits.max_snapshots = " + figure(max_snapshots) +
                      "; raise output.every or limits.max_snapshots");
  const Budget b = estimate_budget(scene, snapshots);
  const std::string makes =
      (scene.generator == "file"
           ? "problem.file holds "
           : "problem.resolution = " + figure(scene.resolution) + " makes about ") +
      figure(b.particles) + " particles in " + std::to_string(scene.dimension) + "D";
  const double max_particles = static_cast<double>(c.integer("limits.max_particles"));
  const double memory = machine_memory_bytes();
  if (!(b.particles <= max_particles))
    throw ConfigError(scene.source + ": " + makes +
                      ", more than limits.max_particles = " + figure(max_particles) +
                      " (they would need about " + gigabytes(b.memory_bytes) +
                      " of memory; this machine has " + gigabytes(memory) +
                      "); lower problem.resolution or raise limits.max_particles");
  if (!(b.memory_bytes <= memory))
    throw ConfigError(scene.source + ": " + makes + ", which need about " +
                      gigabytes(b.memory_bytes) + " of memory, more than this machine's " +
                      gigabytes(memory) + "; lower problem.resolution");
  const double max_output = c.real("limits.max_output_gb") * 1e9;
  if (!(b.output_bytes <= max_output))
    throw ConfigError(scene.source + ": " + figure(snapshots) + " snapshots of " +
                      figure(b.particles) + " particles come to about " +
                      gigabytes(b.output_bytes) +
                      ", more than limits.max_output_gb = " + figure(max_output / 1e9) +
                      "; raise output.every, lower problem.resolution or raise "
                      "limits.max_output_gb");
}

void check_run_length(const Scene& scene, double time, double largest_step) {
  // A step may grow by orders of magnitude during a run (a blast cools), so
  // only a run that would need more than a thousand times the allowed steps
  // at its first step is refused: it cannot finish within time.max_steps.
  constexpr double kGrowth = 1000.0;
  // A first step below time.dt_floor is a time-step collapse, which the run
  // reports itself at step 1, with the particle and a diagnostic snapshot.
  if (largest_step < scene.dt_floor) return;
  const double steps = (scene.t_end - time) / largest_step;
  const double allowed = static_cast<double>(scene.max_steps);
  if (!(steps <= kGrowth * allowed))
    throw ConfigError(scene.source + ": time.end = " + figure(scene.t_end) + " needs about " +
                      figure(steps) + " steps of at most " + figure(largest_step) +
                      " each (the first step's CFL limit), more than " + figure(kGrowth) +
                      " times time.max_steps = " + figure(allowed) +
                      "; lower time.end or raise time.max_steps");
}

}  // namespace sph
