#!/usr/bin/env bash
# Installs the Debian 12 packages a1slam needs to build, test and run (ROS1 included).
# Idempotent and quiet: does nothing when everything is already installed. Run as root.
# --bench also installs PCL (large) and Ceres, which bench_gicp and bench_solver compare against;
# --fuzz also installs clang (libFuzzer), for make fuzz.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libnanoflann-dev libtbb-dev libyaml-cpp-dev libcli11-dev libfmt-dev
  nlohmann-json3-dev zlib1g-dev libpng-dev libcairo2-dev libgtest-dev libgmock-dev libbenchmark-dev
  # ROS 2 bags (read without ROS 2): SQLite3 storage, zstd / lz4 compressed MCAP chunks.
  libsqlite3-dev libzstd-dev liblz4-dev
  # The Python module and its tests.
  python3-dev python3-pybind11 python3-numpy python3-pytest
  # The run report's test in a real browser (headless).
  chromium
  # ROS1 (Debian's own packages): node, bag reading and the end-to-end test.
  ros-core libroscpp-dev librosbag-storage-dev libsensor-msgs-dev libnav-msgs-dev
  libgeometry-msgs-dev libtf2-ros-dev libtf2-msgs-dev libstd-srvs-dev
  # Python message classes, for rostopic in the end-to-end test.
  python3-geometry-msgs python3-nav-msgs python3-sensor-msgs python3-std-srvs python3-tf2-msgs
)

if [ "${1:-}" = "--bench" ]; then
  packages+=(libpcl-dev libceres-dev)
fi
if [ "${1:-}" = "--fuzz" ]; then
  packages+=(clang)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing packages: ${missing[*]}" >&2
  echo "install-deps: run as root (or: sudo $0)" >&2
  exit 1
fi
echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
