# Shared set-up for tools/run and tools/check: make sure Debian's packages are
# present, then configure and build. Sourced, not run.
set -euo pipefail

SPH_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
SPH_PACKAGES=(cmake g++ make clang-format libeigen3-dev libhdf5-dev libsundials-dev libtomlplusplus-dev
              libgtest-dev libbenchmark-dev libcli11-dev
              python3 python3-h5py python3-numpy python3-matplotlib python3-yt)
# The optional MPI build (tools/check --mpi): OpenMPI and its compilers.
SPH_MPI_PACKAGES=(libopenmpi-dev openmpi-bin libhdf5-openmpi-dev)
# Readers whose tests skip, saying why, when they are missing; installed by
# tools/check only with SPH_OPTIONAL_READERS=1 (ParaView is about 400 MB).
SPH_OPTIONAL_PACKAGES=(python3-paraview splash)

sph_install_packages() {
  local missing=()
  for pkg in "$@"; do
    if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
      missing+=("$pkg")
    fi
  done
  [[ ${#missing[@]} -eq 0 ]] && return 0
  if [[ $(id -u) -ne 0 ]]; then
    echo "Missing Debian packages. Install them with:" >&2
    echo "  sudo apt-get update && sudo apt-get install -y ${missing[*]}" >&2
    exit 1
  fi
  echo "Installing Debian packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# sph_build BUILD_DIR [cmake options...]: configure once, then build incrementally.
# SPH_BUILD_TARGETS (e.g. "sph") limits the build to those targets: a first
# tools/run then compiles the program only, not the tests and benchmarks.
sph_build() {
  local dir="$1"; shift
  if [[ ! -f "$dir/CMakeCache.txt" ]]; then
    cmake -S "$SPH_ROOT" -B "$dir" "$@" >/dev/null
  fi
  local targets=()
  for target in ${SPH_BUILD_TARGETS:-}; do targets+=(--target "$target"); done
  if ! cmake --build "$dir" "${targets[@]}" --parallel "$(nproc)" >"$dir/build.log" 2>&1; then
    grep -E -A5 'error|Error' "$dir/build.log" | head -60 >&2
    echo "build failed; full log: $dir/build.log" >&2
    exit 1
  fi
  grep -E 'warning:' "$dir/build.log" >&2 || true
}

# The Debian interpreter sees python3-h5py; a pyenv python3 first on PATH may not.
sph_python() {
  local candidate
  for candidate in /usr/bin/python3 python3; do
    if command -v "$candidate" >/dev/null 2>&1 &&
       "$candidate" -c "import h5py, numpy, matplotlib" >/dev/null 2>&1; then
      command -v "$candidate"
      return 0
    fi
  done
  echo "No Python interpreter can import h5py, numpy and matplotlib;" \
       "install python3-h5py python3-numpy python3-matplotlib" >&2
  return 1
}

# One format for every C++ file (.clang-format at the root, Debian's
# clang-format): prints the files that differ and fails when any does.
sph_check_format() {
  local files
  mapfile -t files < <(cd "$SPH_ROOT" && git ls-files '*.cpp' '*.hpp' '*.h' 2>/dev/null ||
                       find include src tests bench -name '*.cpp' -o -name '*.hpp')
  if ! (cd "$SPH_ROOT" && clang-format --dry-run --Werror "${files[@]}" 2>/tmp/sph-format.$$); then
    grep -E '^[^ ]+:[0-9]+:[0-9]+: error' /tmp/sph-format.$$ | cut -d: -f1 | sort -u | sed 's/^/  not formatted: /' >&2
    rm -f /tmp/sph-format.$$
    echo "C++ files differ from .clang-format; fix with: clang-format -i <files>" >&2
    return 1
  fi
  rm -f /tmp/sph-format.$$
}
