# A program that links the installed GOHOME core without ROS:
#   cmake -S examples/core_consumer -B build -DCMAKE_PREFIX_PATH=<install prefix>
#   cmake --build build && build/gohome_core_consumer <prefix>/share/gohome/models/gohome_interaction.safetensors
cmake_minimum_required(VERSION 3.16)
project(gohome_core_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(gohome_core 0.1 REQUIRED)
add_executable(gohome_core_consumer main.cpp)
target_link_libraries(gohome_core_consumer PRIVATE gohome::core)
