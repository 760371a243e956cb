# The example stage plugin, built by the project as libtofsim_example_stage.so, or on its own
# against an installed tofsim (docs/plugins.md):
#   cmake -S examples/plugin -B build-plugin -DCMAKE_PREFIX_PATH=PREFIX && cmake --build build-plugin
# A plugin needs only the tof headers (tofsim::plugin); the stage registry's symbols come from
# the program that loads it (tofsim exports them, as does the Python module).
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.22)
  project(tofsim_example_stage LANGUAGES CXX)
  find_package(tofsim REQUIRED)
endif()
add_library(tofsim_example_stage MODULE offset_stage.cpp)
target_link_libraries(tofsim_example_stage PRIVATE tofsim::plugin)
if(NOT CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  set_target_properties(tofsim_example_stage PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
endif()
