# Source this file: `source scripts/env.sh`. Gives a shell where the built package,
# `roslaunch gohome ...`, `rostest gohome ...` and the Python tools of .venv all work.
#
# Two Pythons: `python3` on this machine's PATH may be a pyenv shim (3.11.7), while
# Debian's ROS modules (rospy, roslaunch, catkin_pkg) live under /usr/bin/python3 (3.11.2).
# catkin's CMake and `#!/usr/bin/env python3` ROS scripts then fail ("No module named
# 'catkin_pkg'", "import rospy"). The fix used everywhere in this project: .venv is made from
# /usr/bin/python3 with --system-site-packages, and its bin/ comes first on PATH, followed by
# /usr/bin, so every `python3` is the one that sees both ROS and the pip wheels.
_gohome_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)"
export PATH="/usr/bin:$PATH"
if [ -f "$_gohome_root/.ws/devel/setup.bash" ]; then
  # catkin's setup scripts read unset variables (ROS_DISTRO...): relax `set -u` while sourcing.
  case $- in *u*) _gohome_nounset=1; set +u ;; *) _gohome_nounset=0 ;; esac
  # shellcheck disable=SC1091
  source "$_gohome_root/.ws/devel/setup.bash"
  [ "$_gohome_nounset" = 1 ] && set -u
  unset _gohome_nounset
fi
if [ -d "$_gohome_root/.venv/bin" ]; then
  export VIRTUAL_ENV="$_gohome_root/.venv"
  export PATH="$_gohome_root/.venv/bin:$PATH"
fi
export ROS_HOSTNAME="${ROS_HOSTNAME:-localhost}"
export GOHOME_ROOT="$_gohome_root"
unset _gohome_root
