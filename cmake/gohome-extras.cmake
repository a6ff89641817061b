# The Eigen settings that are part of the core's binary interface (CMakeLists.txt, before the
# glibc-hwcaps builds): every target that passes Eigen objects to or from the core compiles with
# them. Included by CMakeLists.txt for this package's own targets, exported with the CMake target
# gohome::core, and given to catkin packages that link ${catkin_LIBRARIES} by catkin_package()
# (CFG_EXTRAS).
set(GOHOME_EIGEN_ABI EIGEN_MAX_ALIGN_BYTES=64 EIGEN_MAX_STATIC_ALIGN_BYTES=16)
add_compile_definitions(${GOHOME_EIGEN_ABI})
