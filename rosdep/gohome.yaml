# rosdep keys that rosdep's own sources lack (docs/deploy.md): add this file as a source, e.g.
#   echo "yaml file://$PWD/rosdep/gohome.yaml" | sudo tee /etc/ros/rosdep/sources.list.d/50-gohome.list
#   rosdep update
# LCM's Python module is on PyPI only; Debian packages the C/C++ library (liblcm-dev).
python3-lcm-pip:
  debian:
    pip:
      packages: [lcm]
  ubuntu:
    pip:
      packages: [lcm]
