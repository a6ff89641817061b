#!/usr/bin/env bash
# Installs everything gohome needs on a fresh Debian 12 machine. Idempotent: safe to rerun.
# Usage: scripts/setup.sh            (apt packages + .venv)
#        GOHOME_SKIP_APT=1 scripts/setup.sh   (only the virtual environment)
#        GOHOME_SKIP_VENV=1 scripts/setup.sh  (only the apt packages: enough to build and install
#                                             the ROS package, e.g. a Docker build stage)
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"

APT_PACKAGES=(
  # build tools and math
  build-essential cmake ninja-build pkg-config libeigen3-dev libgtest-dev libbenchmark-dev
  nlohmann-json3-dev libpugixml-dev pybind11-dev python3-dev python3-venv
  # ROS 1 as packaged by Debian 12 itself (no ROS apt repository is needed)
  catkin libroscpp-dev libnodeletlib-dev libnodelet-dev libnodeletlib-tools pluginlib-dev
  libtf2-ros-dev libtf2-geometry-msgs-dev libgeometry-msgs-dev ros-geometry-msgs libstd-msgs-dev ros-std-msgs
  ros-message-generation ros-message-runtime librostest-dev python3-rostest python3-roslaunch
  python3-rosmaster rosout python3-rostopic python3-rosbag rosbash python3-rosnode python3-rosparam
  python3-rosmsg python3-tf2-ros python3-geometry-msgs python3-visualization-msgs tf2-tools
  libvisualization-msgs-dev ros-visualization-msgs libsensor-msgs-dev ros-sensor-msgs
  libnav-msgs-dev ros-nav-msgs libcv-bridge-dev libros-rosgraph-msgs-dev ros-rosgraph-msgs python3-rosgraph-msgs
  libdiagnostic-updater-dev libdiagnostic-msgs-dev ros-diagnostic-msgs python3-diagnostic-msgs
  # LCM and OpenCV (slim packages: core, imgproc, imgcodecs for PNG output)
  liblcm-dev liblcm-bin libglib2.0-dev
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev
)

if [[ "${GOHOME_SKIP_APT:-0}" != 1 ]]; then
  missing=()
  for p in "${APT_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]})); then
    echo "[setup] installing ${#missing[@]} apt packages"
    SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO=sudo
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
  else
    echo "[setup] apt packages already installed"
  fi
fi

if [[ "${GOHOME_SKIP_VENV:-0}" == 1 ]]; then echo "[setup] done (apt only)"; exit 0; fi
# One venv for ROS tools and training: Debian's python (not pyenv's) so rospy/roslaunch are visible.
if [[ ! -x .venv/bin/python ]]; then
  echo "[setup] creating .venv"
  /usr/bin/python3 -m venv --system-site-packages .venv
fi
stamp=.venv/.gohome-requirements
if ! cmp -s training/requirements.txt "$stamp" 2>/dev/null; then
  echo "[setup] installing Python requirements (torch is a large download)"
  .venv/bin/pip install -q --no-cache-dir --upgrade pip
  .venv/bin/pip install -q --no-cache-dir -r training/requirements.txt
  cp training/requirements.txt "$stamp"
else
  echo "[setup] Python requirements already installed"
fi
echo "[setup] done"
