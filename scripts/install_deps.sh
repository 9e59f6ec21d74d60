#!/usr/bin/env bash
# The one list of Debian packages this project needs. Idempotent: installs only what is
# missing, runs `apt-get update` only when something must be installed and the package
# lists are older than a day (or absent). Works as root on a fresh Debian 12 machine;
# as a normal user it uses sudo when available.
set -euo pipefail

PACKAGES=(
  # build
  build-essential cmake pkg-config git
  # C++ libraries
  libeigen3-dev libceres-dev libopencv-dev libdnnl-dev zlib1g-dev
  libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev libyaml-cpp-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  # fuzzing (make fuzz): clang with libFuzzer and the sanitizer runtimes
  clang-14 libclang-rt-14-dev
  # SHA-256 of weight files in the run report (OpenSSL's libcrypto)
  libssl-dev
  # Python side: training, weight conversion, parity references (Debian's interpreter only)
  python3 python3-numpy python3-torch python3-opencv python3-onnx python3-yaml
  # ONNX Runtime test oracle of the nn parity tests (npm onnxruntime-node, installed by CMake when npm exists)
  nodejs
  libtcmalloc-minimal4
  # headless rendering checks of the HTML reports (tests skip without it)
  chromium
  # real photographs for simulator textures and detector training
  plasma-workspace-wallpapers gimp-data mate-backgrounds lomiri-wallpapers ukui-wallpapers
  # ROS 1 (docs/ros.md): bags (run --bag, convert), supervins_node, its test (roscore, roslaunch,
  # rosbag play/record) and RViz; cmake/Ros1.cmake builds the ROS parts when these are present
  librosbag-storage-dev pluginlib-dev libroscpp-dev libstd-msgs-dev libsensor-msgs-dev libgeometry-msgs-dev
  libnav-msgs-dev libtf2-ros-dev ros-core rviz xvfb scrot
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install_deps: missing packages (${missing[*]}) and not root; run as root" >&2; exit 1
  fi
fi

echo "install_deps: installing ${missing[*]}"
lists=/var/lib/apt/lists
if [ -z "$(find "$lists" -maxdepth 1 -name '*Packages*' -mtime -1 2>/dev/null | head -1)" ]; then
  $SUDO apt-get update -qq
fi
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
