# ROS tests: gtest of the ROS-side helpers and the rostests, all
# registered with ctest (catkin's add_rostest/catkin_add_gtest add ctest entries).
find_package(rostest REQUIRED)

# Built by default, like the core gtests (catkin_add_gtest would leave it out of `all`).
add_executable(test_ros_conversions test/ros/test_conversions.cpp)
target_link_libraries(test_ros_conversions gohome_ros GTest::gtest GTest::gtest_main)
add_test(NAME test_ros_conversions COMMAND test_ros_conversions
  --gtest_output=xml:${CMAKE_BINARY_DIR}/test_results/gohome/gtest-test_ros_conversions.xml)

# The nodelet's message path under the fuzz harness's checks, over its seed corpus and kept
# crash inputs (scripts/fuzz.sh runs the same harness under libFuzzer).
add_executable(replay_ros_conversions fuzz/ros/fuzz_ros_conversions.cpp fuzz/replay_main.cpp)
target_link_libraries(replay_ros_conversions gohome_ros gohome_sim)
set(GOHOME_ROS_FUZZ_INPUTS ${PROJECT_SOURCE_DIR}/fuzz/corpus/fuzz_ros_conversions)
if(EXISTS ${PROJECT_SOURCE_DIR}/fuzz/regressions/fuzz_ros_conversions)
  list(APPEND GOHOME_ROS_FUZZ_INPUTS ${PROJECT_SOURCE_DIR}/fuzz/regressions/fuzz_ros_conversions)
endif()
add_test(NAME replay_ros_conversions COMMAND replay_ros_conversions ${GOHOME_ROS_FUZZ_INPUTS})

# --help answers without a ROS master (a node that called ros::init first would wait for one).
foreach(node predictor_node demo_evaluator)
  add_test(NAME ${node}_help COMMAND ${node} --help)
  set_tests_properties(${node}_help PROPERTIES TIMEOUT 20 PASS_REGULAR_EXPRESSION "^${node}: ")
endforeach()

# Test inputs made at build time (the project ships no data): random weights (ModelConfig
# defaults, K=6, dt=0.1) and, for the regression test, a synthetic scenario.
set(GOHOME_TEST_DATA ${CATKIN_DEVEL_PREFIX}/share/gohome/test_data)
set(GOHOME_TEST_WEIGHTS ${GOHOME_TEST_DATA}/random_weights.safetensors)
add_custom_command(OUTPUT ${GOHOME_TEST_WEIGHTS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GOHOME_TEST_DATA}
  COMMAND gohome_random_weights ${GOHOME_TEST_WEIGHTS} 7
  DEPENDS gohome_random_weights
  COMMENT "random weights for the rostests")
set(GOHOME_TEST_INPUTS ${GOHOME_TEST_WEIGHTS})

# Each rostest uses its own LCM port (tests on one multicast group and port see each other's
# messages) and --no-bond nodelet loads (a bonded loader can abort the manager at teardown).
# predict_rate: the timer mode; lcm_subscriber: scripts/lcm_example_subscriber.py on a live predictor.
set(GOHOME_ROSTEST_DEPS gohome_ros predictor_node gohome_lcm_types)
foreach(t nodelet_and_node bad_input lcm_mirror predict_rate lcm_subscriber diagnostics autoware_adapter burst)
  add_rostest(test/ros/${t}.test ARGS weights:=${GOHOME_TEST_WEIGHTS} DEPENDENCIES ${GOHOME_ROSTEST_DEPS})
endforeach()

if(TARGET gohome_generate)
  set(GOHOME_TEST_SCENARIO ${GOHOME_TEST_DATA}/regression)
  add_custom_command(OUTPUT ${GOHOME_TEST_SCENARIO}/scenario.osm ${GOHOME_TEST_SCENARIO}/scenario_tracks.csv
    COMMAND gohome_generate --layout intersection4 --seed 3 --agents 8 --duration 8
            --name scenario --out-dir ${GOHOME_TEST_SCENARIO}
    DEPENDS gohome_generate
    COMMENT "synthetic scenario for the regression rostest")
  list(APPEND GOHOME_TEST_INPUTS ${GOHOME_TEST_SCENARIO}/scenario.osm)
  # The network predictor runs the bundled models/gohome_interaction.safetensors (fixed in the
  # launch file; its output is compared with test/ros/golden/regression.json, re-recorded by
  # scripts/record_golden.sh); the random weights only give the physics predictor its config.
  add_rostest(test/ros/regression.test
    ARGS weights:=${GOHOME_TEST_WEIGHTS} scenario:=${GOHOME_TEST_SCENARIO}
    DEPENDENCIES ${GOHOME_ROSTEST_DEPS})
else()
  message(WARNING "gohome_generate is not built: the ROS regression rostest is not registered")
endif()

# realdata: the bundled model on a validation slice of the real INTERACTION EP0 recording. The
# data is licensed and never copied into the project: $GOHOME_DATA, else ../shared/data beside the
# source (the rule of training/gohome_training/datasets/splits.py data_root()), resolved here, at
# configure time. Without it the test is still registered: its launch then starts only the test
# node, which skips ("SKIPPED: real data not found at <path>"). Re-run cmake when the data moves.
if(NOT "$ENV{GOHOME_DATA}" STREQUAL "")
  set(GOHOME_REAL_DATA "$ENV{GOHOME_DATA}")
else()
  get_filename_component(_gohome_src_real "${CMAKE_CURRENT_SOURCE_DIR}" REALPATH)
  get_filename_component(GOHOME_REAL_DATA "${_gohome_src_real}/../shared/data" ABSOLUTE)
endif()
if(EXISTS "${GOHOME_REAL_DATA}/interaction/recorded_trackfiles/DR_USA_Intersection_EP0/vehicle_tracks_000.csv"
   AND EXISTS "${GOHOME_REAL_DATA}/interaction/maps/DR_USA_Intersection_EP0.osm")
  set(GOHOME_REAL_DATA_FOUND true)
else()
  set(GOHOME_REAL_DATA_FOUND false)
  message(STATUS "gohome: real data not found at ${GOHOME_REAL_DATA} (set GOHOME_DATA): "
                 "the realdata rostest will skip")
endif()
add_rostest(test/ros/realdata.test
  ARGS data:=${GOHOME_REAL_DATA} data_found:=${GOHOME_REAL_DATA_FOUND}
  DEPENDENCIES ${GOHOME_ROSTEST_DEPS})
# rosunit reports a skipped unittest as passed: let ctest show the skip ("Skipped", not failed)
# from the line the test logs. The ctest name is catkin's (it carries the args): find it.
get_directory_property(_gohome_tests TESTS)
foreach(_t IN LISTS _gohome_tests)
  if(_t MATCHES "rostest_realdata")
    set_tests_properties(${_t} PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED: real data not found at")
  endif()
endforeach()
add_custom_target(gohome_ros_test_data ALL DEPENDS ${GOHOME_TEST_INPUTS})
