#!/usr/bin/env bash
# Installs every Debian 12 package dancerl needs to build, test, run and benchmark.
# Idempotent and non-interactive; nothing is fetched from anywhere but Debian's mirrors.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git clang-format
  # DDS: Fast DDS 2.9 + code generator (fastddsgen needs a JRE the package does not pull in)
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools default-jre-headless
  # physics: MuJoCo 2.2 (its CMake config fails without qhull)
  libmujoco-dev libqhull-dev
  # maths, video, storage, audio
  libeigen3-dev libopencv-dev libsqlite3-dev sqlite3 libaubio-dev libsndfile1-dev
  libzip-dev zlib1g-dev libsamplerate0-dev nlohmann-json3-dev libcli11-dev ffmpeg
  # dancerl dashboard: HTTP server (header + shared library)
  libcpp-httplib-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev python3-numpy python3-torch assimp-utils
  # the dashboard's browser test (headless)
  chromium
  # PyTorch's BLAS for bench/diffusion_vs_torch.sh (the reference BLAS is ~25x slower; the
  # script selects it for the torch process through LD_LIBRARY_PATH)
  libopenblas0-pthread
  # dancerl's large matrix products (core/nn/gemm.hpp): OpenBLAS's headers and the pthread
  # build (thread-safe when core/nn's workers call it at once; set to 1 thread per call)
  libopenblas-pthread-dev
  # multi-host tests (network namespaces, nftables), plotting, benchmarks' CPU time
  iproute2 nftables procps openssl time
  # dancerl launch cluster (ssh, scp); its test runs an sshd of its own
  openssh-client openssh-server
  # dancerl launch slurm (sbatch, scontrol, sinfo, srun); its test runs a Slurm of its own
  # (slurmctld, slurmd, munged)
  slurm-wlm munge
)

export DEBIAN_FRONTEND=noninteractive
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi
echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
