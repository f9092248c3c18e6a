#!/usr/bin/env bash
# The MPI build's checks (ctest label mpi), each run on loopback with
# mpirun --oversubscribe: 4 ranks on 2 cores is fine for correctness.
#   mpi_test.sh SPH CASE
# Cases:
#   same_sedov3d, same_sod3d  one process and 2, 3, 4 ranks give the same
#                             final snapshot, bit for bit (sph diff)
#   restart                   a snapshot of one process continues on 3 ranks,
#                             and one of 2 ranks on one process, bit for bit,
#                             with global and with individual steps
#   too_many_ranks            more ranks than particles: one clear error from
#                             rank 0, exit 2, no hang
#   unwritable_output         an output folder nobody can create: one error,
#                             non-zero exit, no hang
#   same_sedov3d_individual,  the same with individual time steps (the wake-up
#   same_sod3d_individual     limiter across ranks)
#   rebalance                 the box cut again at every step (parallel.rebalance
#                             = 1): particles move ranks, the answers do not
#   arkode                    refused on several ranks, with what would work
#   pressure_energy           the same for density.formulation = "pressure_energy"
#   scaling_tool              tools/mpi_scaling runs and prints its tables and model
set -euo pipefail
SPH=$1
CASE=$2
export OMP_NUM_THREADS=1
# Containers run as root; loopback needs no binding to cores.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl_vader_single_copy_mechanism=none OMPI_MCA_rmaps_base_oversubscribe=1
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"
mpi() { local n=$1; shift; mpirun -n "$n" --oversubscribe --bind-to none "$SPH" "$@"; }
fail() { echo "FAIL: $*"; exit 1; }

# A 2D Sod run on 2 ranks with the overrides "$@" is refused: exit 2, one
# error line naming the way out ($1), no output folder.
refused_on_two_ranks() {
  local way_out=$1; shift
  set +e
  mpi 2 run sod --set problem.dimension=2 --set problem.resolution=32 "$@" \
    --out refused > out.txt 2> err.txt
  local rc=$?
  set -e
  cat err.txt
  [[ $rc -eq 2 ]] || fail "exit status $rc, not 2"
  [[ $(grep -c "^error:" err.txt) -eq 1 ]] || fail "not one error line"
  grep -qF "$way_out" err.txt || fail "no way out named"
  [[ ! -e refused ]] || fail "an output folder was made"
}

same_answers() {
  "$SPH" run "$@" --out one --quiet > /dev/null
  local last
  last=$(ls one/snapshot_*.h5 | tail -1)
  for n in 2 3 4; do
    mpi "$n" run "$@" --out "ranks$n" --quiet > /dev/null
    "$SPH" diff "$last" "ranks$n/$(basename "$last")" || fail "$n ranks differ from one process"
  done
}

case "$CASE" in
  same_sedov3d)
    # Cullen & Dehnen viscosity and switched conductivity: every halo refresh.
    same_answers sedov --set problem.dimension=3 --set problem.resolution=16 --set time.end=0.02
    ;;
  same_sod3d)
    same_answers sod --set problem.dimension=3 --set problem.resolution=64 --set time.end=0.05
    ;;
  same_sedov3d_individual)
    same_answers sedov --set problem.dimension=3 --set problem.resolution=16 --set time.end=0.02 \
      --set integrator.leapfrog.time_steps='"individual"'
    ;;
  same_sod3d_individual)
    same_answers sod --set problem.dimension=3 --set problem.resolution=64 --set time.end=0.05 \
      --set integrator.leapfrog.time_steps='"individual"'
    ;;
  rebalance)
    S=(sod --set problem.dimension=3 --set problem.resolution=64 --set time.end=0.05)
    "$SPH" run "${S[@]}" --out one --quiet > /dev/null
    for steps in global individual; do
      mpi 3 run "${S[@]}" --set parallel.rebalance=1.0 \
        --set integrator.leapfrog.time_steps="\"$steps\"" --out "three_$steps" --quiet > /dev/null
      grep -Eq '"repartitions": [1-9]' "three_$steps/summary.json" || fail "no repartition ($steps)"
    done
    "$SPH" diff one/snapshot_0001.h5 three_global/snapshot_0001.h5 ||
      fail "repartitioned global steps differ from one process"
    "$SPH" run "${S[@]}" --set integrator.leapfrog.time_steps='"individual"' --out one_ind \
      --quiet > /dev/null
    "$SPH" diff one_ind/snapshot_0001.h5 three_individual/snapshot_0001.h5 ||
      fail "repartitioned individual steps differ from one process"
    ;;
  restart)
    for steps in global individual; do
      S=(sedov --set problem.dimension=3 --set problem.resolution=16 --set time.end=0.02
         --set output.every=0.01 --set integrator.leapfrog.time_steps="\"$steps\"")
      "$SPH" run "${S[@]}" --out "one_$steps" --quiet > /dev/null
      mpi 3 run "${S[@]}" --restart "one_$steps/snapshot_0001.h5" --out "three_$steps" \
        --quiet > /dev/null
      "$SPH" diff "one_$steps/snapshot_0002.h5" "three_$steps/snapshot_0002.h5" ||
        fail "3 ranks continuing a one-process snapshot ($steps steps)"
      mpi 2 run "${S[@]}" --out "two_$steps" --quiet > /dev/null
      "$SPH" run "${S[@]}" --restart "two_$steps/snapshot_0001.h5" --out "back_$steps" \
        --quiet > /dev/null
      "$SPH" diff "one_$steps/snapshot_0002.h5" "back_$steps/snapshot_0002.h5" ||
        fail "one process continuing a 2-rank snapshot ($steps steps)"
    done
    ;;
  too_many_ranks)
    set +e
    mpi 4 run uniform_box --set problem.dimension=1 --set problem.resolution=3 --out tiny \
      > out.txt 2> err.txt
    rc=$?
    set -e
    cat out.txt err.txt
    [[ $rc -ne 0 ]] || fail "exit status 0"
    [[ $(grep -c "ranks is more than" err.txt) -eq 1 ]] || fail "not one error line from rank 0"
    [[ ! -e tiny ]] || fail "an output folder was made"
    ;;
  unwritable_output)
    touch not_a_folder
    set +e
    mpi 2 run sod --set problem.dimension=2 --set problem.resolution=32 \
      --out not_a_folder/out > out.txt 2> err.txt
    rc=$?
    set -e
    cat out.txt err.txt
    [[ $rc -ne 0 ]] || fail "exit status 0"
    [[ $(grep -c "^error:" err.txt) -eq 1 ]] || fail "not one error line"
    ;;
  arkode)
    refused_on_two_ranks 'use integrator.name = "leapfrog" or one rank' \
      --set integrator.name='"arkode"'
    ;;
  pressure_energy)
    refused_on_two_ranks 'use one rank or density.formulation = "density_energy"' \
      --set density.formulation='"pressure_energy"'
    ;;
  scaling_tool)
    TOOLS=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../tools" && pwd)
    python3 "$TOOLS/mpi_scaling" --sph "$SPH" --ranks 1 2 --resolution 12 --per-rank 1000 \
      --end 0.001 > scaling.txt
    cat scaling.txt
    for heading in "Strong scaling" "Weak scaling" "Model"; do
      grep -q "$heading" scaling.txt || fail "no $heading table"
    done
    # Two ranks exchange a halo: its size and bytes are counted.
    awk '$1 == 2 && $9 > 0 && $10 > 0 {found = 1} END {exit !found}' scaling.txt ||
      fail "the 2-rank rows report no halo"
    ;;
  *)
    fail "unknown case $CASE"
    ;;
esac
echo "ok: $CASE"
