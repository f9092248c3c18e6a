// What a scene will cost, known before anything is allocated or written:
// particles (from the generator's estimate), memory, snapshot count and
// snapshot bytes. A scene that passes its limits (the [limits] keys) or the
// machine's memory is refused with the figures, as bad input (exit 2): a
// resolution of 1e9 used to run for minutes up to gigabytes with no message,
// or end in std::bad_alloc, and output.every = 1e-7 asked for 2e6 snapshots.
#pragma once

#include "sph/config.hpp"

namespace sph {

struct Scene;

// The [limits] keys of every scene.
Schema budget_keys();

struct Budget {
  double particles = 0;
  double memory_bytes = 0;  // peak resident memory of the run, estimated
  double snapshots = 0;     // including the initial one
  double output_bytes = 0;  // all snapshots together
};

// `snapshots` is the number of snapshots the schedule asks for, as a double
// because a tiny output.every can ask for more than any integer holds.
Budget estimate_budget(const Scene& scene, double snapshots);

// Throws ConfigError naming the key to change when a figure passes its limit.
void check_budget(const Scene& scene, double snapshots);

// Refuses a time.end the run cannot reach within time.max_steps: `time` is
// where it starts and `largest_step` an upper bound of its first step (a
// time.end of 1e308 used to run for ever, statistics.csv growing 11 MB in
// 30 s).
void check_run_length(const Scene& scene, double time, double largest_step);

// Physical memory of this machine, in bytes.
double machine_memory_bytes();

}  // namespace sph
