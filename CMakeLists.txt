cmake_minimum_required(VERSION 3.16)
project(gohome VERSION 0.1.0 LANGUAGES CXX)

# The core (gohome_core) builds with plain CMake; the ROS parts build when catkin is found
# (or are forced off with -DGOHOME_WITH_ROS=OFF).
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# The Python package's build (scikit-build-core) links the core as a shared library too, so that
# the wheel carries it with its glibc-hwcaps levels (below; cmake/python.cmake).
if(SKBUILD)
  set(BUILD_SHARED_LIBS ON)
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# Off by default: the product kernels pick AVX-512 / AVX2+FMA / plain at run time, so one build
# runs on any x86-64 CPU. ON builds for the build machine only; it is PUBLIC because it changes
# Eigen's alignment and so the ABI of every type that holds an Eigen matrix.
option(GOHOME_NATIVE "Build for this machine's CPU only (-march=native, not portable)" OFF)
option(GOHOME_BUILD_TESTS "Build the gtest suites" ON)
# catkin's switch for tests wins when it is given (catkin_make -DCATKIN_ENABLE_TESTING=OFF).
if(DEFINED CATKIN_ENABLE_TESTING AND NOT CATKIN_ENABLE_TESTING)
  set(GOHOME_BUILD_TESTS OFF)
endif()
option(GOHOME_BUILD_PYTHON "Build the Python bindings (pybind11)" ON)

# -DGOHOME_WITH_ROS=OFF skips even the catkin lookup (which needs Debian's python, see scripts/env.sh).
if(NOT DEFINED GOHOME_WITH_ROS OR GOHOME_WITH_ROS)
  find_package(catkin QUIET COMPONENTS roscpp)
endif()
if(catkin_FOUND)
  option(GOHOME_WITH_ROS "Build the ROS nodelet, messages and tools" ON)
else()
  set(GOHOME_WITH_ROS OFF)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

include(cmake/gohome-extras.cmake)   # the core's Eigen ABI (below), for every target here
if(GOHOME_WITH_ROS)
  include(cmake/ros.cmake)   # catkin_package(), messages, nodelet, LCM, tools
endif()

# ---- core library -------------------------------------------------------------------------
file(GLOB GOHOME_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
# The product kernels: one file per instruction set, each with its own flags (kernels/gemm.hpp).
set(GOHOME_KERNEL_SOURCES src/core/kernels/gemm.cpp src/core/kernels/gemm_generic.cpp
    src/core/kernels/gemm_avx2.cpp src/core/kernels/gemm_avx512.cpp)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|i.86")
  set_source_files_properties(src/core/kernels/gemm_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
  set_source_files_properties(src/core/kernels/gemm_avx512.cpp PROPERTIES
                              COMPILE_OPTIONS "-mavx512f;-mavx512dq;-mfma;-Wno-maybe-uninitialized")
endif()
# One definition of a core library target: the core below and its glibc-hwcaps builds (after it)
# differ only in the library type, -march and where the file goes.
# Eigen's alignment follows the widest vector the compiler targets (16 bytes baseline, 32 AVX,
# 64 AVX-512): heap blocks (plain malloc at 16, a malloc with an offset above it) and the layout of
# fixed-size members. The glibc-hwcaps builds and whatever links the core (a baseline build) pass
# Eigen objects to each other and free each other's blocks, so every one of them holds the same
# values, GOHOME_EIGEN_ABI (cmake/gohome-extras.cmake): heap blocks at 64 bytes, fixed-size at 16.
function(gohome_core_library name)
  add_library(${name} ${ARGN} ${GOHOME_CORE_SOURCES} ${GOHOME_KERNEL_SOURCES})
  target_include_directories(${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
  target_link_libraries(${name} PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  target_compile_definitions(${name} PUBLIC $<$<CONFIG:Release>:EIGEN_NO_DEBUG> ${GOHOME_EIGEN_ABI})
endfunction()
gohome_core_library(gohome_core)
if(GOHOME_NATIVE)
  target_compile_options(gohome_core PUBLIC -march=native)
endif()

# ---- the core again for newer x86-64 levels (glibc-hwcaps) ---------------------------------
# The product kernels pick AVX-512 / AVX2 / plain at run time, but the rest of the core (Eigen's
# element-wise work, layer norms, attention, the featurizer, the sampler) compiles for baseline
# x86-64 (SSE2). So the shared core is built twice more, with -march=x86-64-v3 (AVX2, FMA) and
# -march=x86-64-v4 (AVX-512), as glibc-hwcaps/<level>/libgohome_core.so beside the baseline one.
# glibc's loader (2.33 and later) loads the best level this CPU runs, for every program and module
# linked to the library (docs/benchmarks.md, "glibc-hwcaps": 24 % off a lane-frame target on AVX-512). A static
# core (plain CMake) stays baseline only.
set(GOHOME_HWCAPS_LEVELS "")
get_target_property(GOHOME_CORE_TYPE gohome_core TYPE)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux" AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64"
   AND GOHOME_CORE_TYPE STREQUAL "SHARED_LIBRARY" AND NOT GOHOME_NATIVE)
  option(GOHOME_HWCAPS "Also build the shared core for x86-64-v3 and x86-64-v4 (glibc-hwcaps)" ON)
  if(GOHOME_HWCAPS)
    set(GOHOME_HWCAPS_LEVELS x86-64-v3 x86-64-v4)
  endif()
endif()
if(CMAKE_LIBRARY_OUTPUT_DIRECTORY)
  set(GOHOME_LIB_OUTPUT_DIR ${CMAKE_LIBRARY_OUTPUT_DIRECTORY})
else()
  set(GOHOME_LIB_OUTPUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
endif()
foreach(level ${GOHOME_HWCAPS_LEVELS})
  string(REPLACE "-" "_" id ${level})
  gohome_core_library(gohome_core_${id} SHARED)
  target_compile_options(gohome_core_${id} PRIVATE -march=${level})
  set_target_properties(gohome_core_${id} PROPERTIES OUTPUT_NAME gohome_core
                        LIBRARY_OUTPUT_DIRECTORY ${GOHOME_LIB_OUTPUT_DIR}/glibc-hwcaps/${level})
  add_dependencies(gohome_core gohome_core_${id})  # whatever links the core finds its levels built
endforeach()

# ---- install: the core library, its headers and a CMake config (find_package(gohome_core),
# target gohome::core), for a package that links the core without ROS. Under catkin the library
# goes where catkin_package() says it is (lib/); a plain CMake build follows GNUInstallDirs.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
if(GOHOME_WITH_ROS)
  set(GOHOME_INSTALL_LIBDIR ${CATKIN_GLOBAL_LIB_DESTINATION})
  set(GOHOME_INSTALL_BINDIR ${CATKIN_PACKAGE_BIN_DESTINATION})
  set(GOHOME_INSTALL_DATADIR ${CATKIN_PACKAGE_SHARE_DESTINATION})
else()
  set(GOHOME_INSTALL_LIBDIR ${CMAKE_INSTALL_LIBDIR})
  set(GOHOME_INSTALL_BINDIR ${CMAKE_INSTALL_BINDIR})
  set(GOHOME_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/gohome)
endif()
set(GOHOME_INSTALL_CMAKEDIR ${GOHOME_INSTALL_LIBDIR}/cmake/gohome_core)
set_target_properties(gohome_core PROPERTIES EXPORT_NAME core)
install(TARGETS gohome_core EXPORT gohome_coreTargets
  ARCHIVE DESTINATION ${GOHOME_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${GOHOME_INSTALL_LIBDIR})
foreach(level ${GOHOME_HWCAPS_LEVELS})
  string(REPLACE "-" "_" id ${level})
  install(TARGETS gohome_core_${id} LIBRARY DESTINATION ${GOHOME_INSTALL_LIBDIR}/glibc-hwcaps/${level})
endforeach()
# The inference headers only: the scene generator (gohome/sim) is not part of the installed API.
install(DIRECTORY include/gohome DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} PATTERN sim EXCLUDE)
install(EXPORT gohome_coreTargets NAMESPACE gohome:: DESTINATION ${GOHOME_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/gohome_coreConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/gohome_coreConfig.cmake INSTALL_DESTINATION ${GOHOME_INSTALL_CMAKEDIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/gohome_coreConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/gohome_coreConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/gohome_coreConfigVersion.cmake DESTINATION ${GOHOME_INSTALL_CMAKEDIR})
# The bundled weights and their model card: the predictor's default model_paths.
install(FILES models/gohome_interaction.safetensors models/MODEL_CARD.md
  DESTINATION ${GOHOME_INSTALL_DATADIR}/models)

# ---- scene generator and geodesy (tests, demo, bench, training smoke data; never inference) --
file(GLOB GOHOME_SIM_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/sim/*.cpp)
# Static: only the tools, tests and the bindings link it, so nothing of it is installed.
add_library(gohome_sim STATIC ${GOHOME_SIM_SOURCES})
target_link_libraries(gohome_sim PUBLIC gohome_core)
target_compile_options(gohome_sim PRIVATE -Wall -Wextra)

# ---- command-line tools of the core (demo-scene, bench) ------------------------------------
file(GLOB GOHOME_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cpp)
foreach(src ${GOHOME_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} gohome_sim)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src/tools)  # cli.hpp
endforeach()
file(GLOB GOHOME_TOOL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/tools/*.cpp)
foreach(src ${GOHOME_TOOL_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} gohome_sim)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src/tools)  # cli.hpp
  install(TARGETS ${name} RUNTIME DESTINATION ${GOHOME_INSTALL_BINDIR})
endforeach()

# ---- Python bindings: the module lands inside training/gohome_training --------------------
if(GOHOME_BUILD_PYTHON)
  include(cmake/python.cmake)
endif()

# ---- tests -------------------------------------------------------------------------------
# ---- fuzz harnesses (fuzz/; docs/reliability.md) -------------------------------------------
# GOHOME_FUZZ (clang, scripts/fuzz.sh): libFuzzer executables fuzz_<name>. With the tests, each
# harness is also built as replay_<name>, which runs it over its seed corpus and kept crash inputs.
option(GOHOME_FUZZ "Build the libFuzzer harnesses (needs clang)" OFF)
file(GLOB GOHOME_FUZZ_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/fuzz/fuzz_*.cpp)
foreach(src ${GOHOME_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  if(GOHOME_FUZZ)
    add_executable(${name} ${src})
    target_link_libraries(${name} gohome_sim)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()

if(GOHOME_BUILD_TESTS)
  enable_testing()
  foreach(src ${GOHOME_FUZZ_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    string(REPLACE "fuzz_" "replay_" replay ${name})
    add_executable(${replay} ${src} ${PROJECT_SOURCE_DIR}/fuzz/replay_main.cpp)
    target_link_libraries(${replay} gohome_sim)
    set(inputs ${PROJECT_SOURCE_DIR}/fuzz/corpus/${name})
    if(EXISTS ${PROJECT_SOURCE_DIR}/fuzz/regressions/${name})
      list(APPEND inputs ${PROJECT_SOURCE_DIR}/fuzz/regressions/${name})
    endif()
    add_test(NAME ${replay} COMMAND ${replay} ${inputs})
  endforeach()
  find_package(GTest REQUIRED)
  file(GLOB GOHOME_CORE_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/core/test_*.cpp)
  foreach(src ${GOHOME_CORE_TESTS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} gohome_sim GTest::gtest GTest::gtest_main Threads::Threads)
    target_compile_definitions(${name} PRIVATE GOHOME_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    # One ctest entry per executable; gtest XML for catkin_test_results.
    add_test(NAME ${name} COMMAND ${name} --gtest_output=xml:${CMAKE_BINARY_DIR}/test_results/gohome/gtest-${name}.xml)
  endforeach()
  # The forced plain path: the generic product kernel (kernels/gemm.hpp) in the baseline build of
  # the core (glibc's loader kept off the glibc-hwcaps levels). The kernels, layers, model and the
  # golden predictions must hold on it too, whatever this CPU's best path is; test_gemm checks
  # that the loader took the build each entry asks for.
  set(GOHOME_PLAIN_ENV GOHOME_KERNEL=generic)
  if(GOHOME_HWCAPS_LEVELS)
    list(APPEND GOHOME_PLAIN_ENV "GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX512F,-AVX2"
         GOHOME_EXPECT_BUILD_LEVEL=x86-64)
    target_compile_definitions(test_gemm PRIVATE GOHOME_HWCAPS_BUILT)
  endif()
  foreach(name test_gemm test_layers test_model test_predictor)
    add_test(NAME ${name}_plain COMMAND ${name}
             --gtest_output=xml:${CMAKE_BINARY_DIR}/test_results/gohome/gtest-${name}_plain.xml)
    set_tests_properties(${name}_plain PROPERTIES ENVIRONMENT "${GOHOME_PLAIN_ENV}")
  endforeach()
  # The x86-64-v3 (AVX2) build on a CPU that would load the x86-64-v4 one (on an AVX2 CPU the same
  # as the default entries; test_gemm expects the best level up to the one asked for).
  if("x86-64-v4" IN_LIST GOHOME_HWCAPS_LEVELS)
    foreach(name test_gemm test_layers test_model test_predictor)
      add_test(NAME ${name}_x86_64_v3 COMMAND ${name}
               --gtest_output=xml:${CMAKE_BINARY_DIR}/test_results/gohome/gtest-${name}_x86_64_v3.xml)
      set_tests_properties(${name}_x86_64_v3 PROPERTIES ENVIRONMENT
                           "GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX512F;GOHOME_EXPECT_BUILD_LEVEL=x86-64-v3")
    endforeach()
  endif()
  # The tools refuse malformed numbers (cli.hpp) instead of reading them as 0.
  add_test(NAME tools_reject_bad_numbers COMMAND ${CMAKE_COMMAND}
           -DGENERATE=$<TARGET_FILE:gohome_generate> -DBENCH=$<TARGET_FILE:bench_pipeline>
           -DDEMO=$<TARGET_FILE:gohome_predict_demo> -DRANDOM_WEIGHTS=$<TARGET_FILE:gohome_random_weights>
           -DOUT=${CMAKE_BINARY_DIR}/tools_cli_test -P ${PROJECT_SOURCE_DIR}/test/tools_cli.cmake)
  if(GOHOME_WITH_ROS)
    include(cmake/ros_tests.cmake OPTIONAL)
  endif()
endif()
