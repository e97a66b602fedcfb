#!/usr/bin/env bash
# Installs the exact Debian 12 packages sphfem builds and runs with.
# Idempotent: packages already present are skipped, so `make test` can call it every time.
#   SPHFEM_NO_DEALII=1  skip deal.II (the SPH side builds and tests without it).
set -euo pipefail

pkgs=(
  build-essential cmake pkg-config
  libeigen3-dev            # 3.4.0   small dense linear algebra (materials/, sph/)
  libtomlplusplus-dev      # 3.3.0   case files
  libcli11-dev             # 2.1.2   command line
  libfmt-dev               # 9.1.0   formatting
  nlohmann-json3-dev       # 3.11.2  summary.json / metrics.json
  libvtk9-dev              # 9.1.0   VTU/PVD output and readers (sph/, compare/)
  libgtest-dev googletest  # 1.12.1  tests
  libbenchmark-dev         # 1.7.1   micro-benchmarks
  libomp-dev               #         OpenMP runtime headers
  libopenmpi-dev openmpi-bin # 4.1.4 MPI-parallel solvers (parallel/, issue 14); mpirun
  libmetis-dev             # 5.1.0   the node-set partition (parallel/partition.h)
  python3-matplotlib python3-numpy   # report figures (Debian's /usr/bin/python3)
  python3-sympy            # 1.11.1  verification/generate_mms.py (regenerates the committed MMS source terms)
  strace                   # 6.1     scripts/install_check.sh: nothing of the source tree read from an install
  # make test-race / make fuzz (docs/DEVELOPING.md): Clang, LLVM's OpenMP runtime with its Archer
  # race-checker tool (/usr/lib/llvm-14/lib/libarcher.so), and the sanitizer + libFuzzer runtimes
  # (a Recommends of clang-14 that --no-install-recommends skips, so it is named here).
  clang-14                 # 14.0.6
  libomp-14-dev            # 14.0.6  libomp.so, libarcher.so
  libclang-rt-14-dev       # 14.0.6  libclang_rt.{asan,ubsan,tsan,fuzzer}
)
if [ "${SPHFEM_NO_DEALII:-0}" != "1" ]; then
  pkgs+=(libdeal.ii-dev)   # 9.4.1   finite-element reference solver (fem_reference/)
fi

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#pkgs[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
