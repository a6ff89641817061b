# ROS 1 parts of the package: catkin_package(), messages, the
# predictor nodelet, LCM mirror and tools. Included from CMakeLists.txt before the core targets
# (gohome_core is referenced by name; CMake resolves it when generating).
find_package(catkin REQUIRED COMPONENTS
  roscpp nodelet pluginlib std_msgs geometry_msgs visualization_msgs nav_msgs
  tf2 tf2_ros tf2_geometry_msgs diagnostic_updater diagnostic_msgs message_generation)

add_message_files(DIRECTORY msg FILES
  MapLanelet.msg LaneletMap.msg ObjectClass.msg
  TrackedObject.msg TrackedObjectArray.msg
  PredictedTrajectory.msg ObjectPrediction.msg PredictionArray.msg
  # Autoware's perception layout, for the nodelet's optional adapters (docs/ros.md)
  AutowareObjectClassification.msg AutowareShape.msg
  AutowareTrackedObjectKinematics.msg AutowareTrackedObject.msg AutowareTrackedObjects.msg
  AutowarePredictedPath.msg AutowarePredictedObjectKinematics.msg AutowarePredictedObject.msg
  AutowarePredictedObjects.msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES gohome_core gohome_ros
  CFG_EXTRAS gohome-extras.cmake   # the core's Eigen ABI, for packages that link it
  CATKIN_DEPENDS message_runtime roscpp nodelet pluginlib std_msgs geometry_msgs visualization_msgs
                 nav_msgs tf2 tf2_ros tf2_geometry_msgs diagnostic_updater diagnostic_msgs
)

# ---- LCM: C++ (headers) and Python types generated from lcm_types/ at build time ------------
# lcm.pc needs glib-2.0, which liblcm-dev does not pull in, so pkg-config fails: find by hand.
find_path(LCM_INCLUDE_DIR lcm/lcm-cpp.hpp)
find_library(LCM_LIBRARY lcm)
find_program(LCM_GEN lcm-gen)
if(NOT LCM_INCLUDE_DIR OR NOT LCM_LIBRARY OR NOT LCM_GEN)
  message(FATAL_ERROR "LCM not found (lcm/lcm-cpp.hpp, liblcm, lcm-gen): run scripts/setup.sh")
endif()
set(GOHOME_LCM_TYPES ${PROJECT_SOURCE_DIR}/lcm_types/gohome_predictions.lcm)
set(GOHOME_LCM_CPP_DIR ${CMAKE_CURRENT_BINARY_DIR}/lcm_gen)
# Python types go next to the generated message modules, so devel/setup.bash puts them on PYTHONPATH.
set(GOHOME_LCM_PY_DIR ${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_PYTHON_DESTINATION})
set(GOHOME_LCM_STRUCTS trajectory_t object_prediction_t predictions_t)
set(GOHOME_LCM_OUTPUTS)
foreach(s ${GOHOME_LCM_STRUCTS})
  list(APPEND GOHOME_LCM_OUTPUTS ${GOHOME_LCM_CPP_DIR}/gohome_lcm/${s}.hpp
                                 ${GOHOME_LCM_PY_DIR}/gohome_lcm/${s}.py)
endforeach()
add_custom_command(
  OUTPUT ${GOHOME_LCM_OUTPUTS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GOHOME_LCM_CPP_DIR} ${GOHOME_LCM_PY_DIR}
  COMMAND ${LCM_GEN} --cpp --cpp-hpath ${GOHOME_LCM_CPP_DIR} ${GOHOME_LCM_TYPES}
  COMMAND ${LCM_GEN} --python --ppath ${GOHOME_LCM_PY_DIR} ${GOHOME_LCM_TYPES}
  DEPENDS ${GOHOME_LCM_TYPES}
  COMMENT "lcm-gen: C++ and Python types of lcm_types/gohome_predictions.lcm")
add_custom_target(gohome_lcm_types ALL DEPENDS ${GOHOME_LCM_OUTPUTS})

# ---- OpenCV (demo renderer): found by hand, because Debian ships OpenCVConfig.cmake only in the
# full libopencv-dev, and the package needs only the core, imgproc and imgcodecs parts
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
find_library(OPENCV_CORE_LIBRARY opencv_core)
find_library(OPENCV_IMGPROC_LIBRARY opencv_imgproc)
find_library(OPENCV_IMGCODECS_LIBRARY opencv_imgcodecs)

# ---- the ROS library: conversions, track history, LCM mirror, the predictor nodelet ---------
add_library(gohome_ros SHARED
  src/ros/conversions.cpp
  src/ros/track_history.cpp
  src/ros/lcm_mirror.cpp
  src/ros/predictor_nodelet.cpp)
target_include_directories(gohome_ros PUBLIC
  ${PROJECT_SOURCE_DIR}/include ${GOHOME_LCM_CPP_DIR} ${catkin_INCLUDE_DIRS} ${LCM_INCLUDE_DIR})
target_link_libraries(gohome_ros PUBLIC gohome_core ${catkin_LIBRARIES} ${LCM_LIBRARY})
target_compile_options(gohome_ros PRIVATE -Wall -Wextra)
add_dependencies(gohome_ros ${PROJECT_NAME}_generate_messages_cpp gohome_lcm_types)

# The standalone node: the same nodelet class, loaded in-process without pluginlib.
add_executable(predictor_node src/ros/predictor_node.cpp)
target_link_libraries(predictor_node gohome_ros)

# Demo evaluator: ADE/FDE against the tracks that follow, and the PNG.
if(OPENCV_INCLUDE_DIR AND OPENCV_CORE_LIBRARY AND OPENCV_IMGPROC_LIBRARY AND OPENCV_IMGCODECS_LIBRARY)
  add_executable(demo_evaluator src/ros/demo_evaluator.cpp)
  target_include_directories(demo_evaluator PRIVATE ${OPENCV_INCLUDE_DIR})
  target_link_libraries(demo_evaluator gohome_ros
    ${OPENCV_IMGCODECS_LIBRARY} ${OPENCV_IMGPROC_LIBRARY} ${OPENCV_CORE_LIBRARY})
else()
  message(WARNING "OpenCV core/imgproc/imgcodecs not found: demo_evaluator is not built")
endif()

# catkin_package(LIBRARIES gohome_ros) promises lib/, where the plugin description points too.
install(TARGETS gohome_ros
  LIBRARY DESTINATION ${CATKIN_GLOBAL_LIB_DESTINATION})
install(TARGETS predictor_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
if(TARGET demo_evaluator)
  install(TARGETS demo_evaluator RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY launch config rviz lcm_types DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY include/gohome_ros DESTINATION ${CATKIN_GLOBAL_INCLUDE_DESTINATION})
# The LCM types for subscribers in vehicle software: C++ headers and the Python package.
install(DIRECTORY ${GOHOME_LCM_CPP_DIR}/gohome_lcm DESTINATION ${CATKIN_GLOBAL_INCLUDE_DESTINATION})
install(DIRECTORY ${GOHOME_LCM_PY_DIR}/gohome_lcm DESTINATION ${CATKIN_GLOBAL_PYTHON_DESTINATION}
  PATTERN __pycache__ EXCLUDE)
# Plain install, not catkin_install_python: its devel-space relays pin /usr/bin/python3, which lacks
# the .venv wheels (numpy, pandas, pyproj, lcm) that the readers and the LCM example need; with no
# relay, roslaunch runs scripts/* from the package, through `env python3` (.venv, scripts/env.sh).
install(PROGRAMS scripts/map_loader scripts/scenario_player scripts/gohome_ros_io.py
  scripts/lcm_example_subscriber.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
