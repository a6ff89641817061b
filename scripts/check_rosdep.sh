#!/usr/bin/env bash
# Resolves every rosdep key of package.xml for Debian 12 (bookworm) against Debian's rosdep keys
# (python3-rosdep2's debian.yaml: the ROS packages), a local checkout of github.com/ros/rosdistro
# (the system and Python keys) and rosdep/gohome.yaml, without touching /etc/ros (a private
# ROS_HOME and sources list). Not in CI: it needs the rosdistro checkout and python3-rosdep2.
#   scripts/check_rosdep.sh ROSDISTRO_DIR
# Prints "key -> packages" per key; exits 1 when a key does not resolve.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
case "${1:-}" in -h|--help|"") sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'; [ -n "${1:-}" ]; exit $? ;; esac
distro="$(cd "$1" && pwd)"
command -v rosdep > /dev/null || { echo "check_rosdep.sh: rosdep not found (apt-get install python3-rosdep2)" >&2; exit 2; }
for f in rosdep/base.yaml rosdep/python.yaml index-v4.yaml noetic/distribution.yaml; do
  [ -f "$distro/$f" ] || { echo "check_rosdep.sh: $distro/$f missing (not a rosdistro checkout?)" >&2; exit 2; }
done
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/sources.list.d"
# Debian's rosdep package maps the ROS packages to Debian's own ROS 1 packaging (its 10-debian.list).
debian_keys=/usr/share/python3-rosdep2/debian.yaml
[ -f "$debian_keys" ] || { echo "check_rosdep.sh: $debian_keys missing (Debian's python3-rosdep2)" >&2; exit 2; }
{ echo "yaml file://$debian_keys debian"
  printf 'yaml file://%s\n' "$distro/rosdep/base.yaml" "$distro/rosdep/python.yaml" "$root/rosdep/gohome.yaml"
} > "$tmp/sources.list.d/20-local.list"
export ROS_HOME="$tmp/ros" ROSDEP_SOURCE_PATH="$tmp/sources.list.d" ROS_DISTRO=noetic \
       ROSDISTRO_INDEX_URL="file://$distro/index-v4.yaml"
rosdep update --rosdistro noetic > "$tmp/update.log" 2>&1 || { cat "$tmp/update.log"; exit 1; }
status=0
for k in $(rosdep keys --from-paths "$root" --ignore-src | sort); do
  if out="$(rosdep resolve "$k" --os=debian:bookworm 2>&1)"; then
    echo "$k -> $(grep -v '^#' <<< "$out" | tr '\n' ' ')"
  else
    echo "$k -> NOT RESOLVED: $out"; status=1
  fi
done
exit "$status"
