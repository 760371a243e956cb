cmake_minimum_required(VERSION 3.22)
project(tofsim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TOF_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TOF_BUILD_BENCH "Build the Google Benchmark programs" ON)
# Checking builds (scripts/sanitize.sh): "address,undefined" or "thread".
set(TOF_SANITIZE "" CACHE STRING "sanitizers to build with, e.g. address,undefined or thread (empty: none)")
# libFuzzer targets under fuzz/ (clang; scripts/fuzz-smoke.sh and fuzz/README.md).
option(TOF_FUZZ "Build the libFuzzer targets (clang)" OFF)

# Every dependency comes from Debian 12's archive (scripts/install-deps.sh).
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(Coin REQUIRED)
find_package(assimp REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(ZLIB REQUIRED)
find_package(muparser REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(PNG REQUIRED)
# stb_image (Debian's libstb-dev: headers under stb/ and a compiled libstb) decodes textures.
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
# Debian's /usr/bin/python3 (-DPython_EXECUTABLE) with numpy: the Python module, and the
# interpreter the tofsim command embeds for Python stages.
set(PYBIND11_FINDPYTHON ON)
find_package(Python COMPONENTS Interpreter Development.Module Development.Embed REQUIRED)
find_package(pybind11 CONFIG REQUIRED)

add_compile_options(-Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers -Werror=return-type)
# CI builds with warnings as errors (.ci/run sets TOF_WERROR in the environment); a user's
# build with another compiler version does not fail on a new warning.
if(DEFINED ENV{TOF_WERROR})
  set(TOF_WERROR_DEFAULT ON)
else()
  set(TOF_WERROR_DEFAULT OFF)
endif()
option(TOF_WERROR "Treat compiler warnings as errors" ${TOF_WERROR_DEFAULT})
if(TOF_WERROR)
  add_compile_options(-Werror)
endif()
# sqrt without the errno branch, so that the lane loops vectorise; results are unchanged
# (IEEE sqrt is exact either way, and nothing reads errno).
add_compile_options(-fno-math-errno)
# Floating-point operations may run speculatively (nothing here reads the exception flags):
# without it GCC keeps a comparison or division under a condition as a branch, and a loop
# with a branch does not vectorise. Values are unchanged.
add_compile_options(-fno-trapping-math)
# No fused multiply-add contraction: GCC contracts by default in C++ (even with
# CMAKE_CXX_EXTENSIONS OFF), and the AVX-512 clone of a lane loop would then round
# differently from the AVX2 and baseline clones, so a result would depend on the machine.
add_compile_options(-ffp-contract=off)

if(TOF_SANITIZE)
  add_compile_options(-fsanitize=${TOF_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${TOF_SANITIZE})
  if(TOF_SANITIZE MATCHES "thread")
    add_compile_definitions(TOF_NO_TARGET_CLONES)  # see include/tof/core/target_clones.h
    add_compile_definitions(TOF_SYSTEM_ALLOCATOR)  # see include/tof/core/frame.h
  endif()
endif()
if(TOF_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TOF_FUZZ needs clang: CC=clang CXX=clang++ cmake -DTOF_FUZZ=ON ...")
  endif()
  # Coverage for tofsim's own code; the fuzz programs add libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

if(TOF_BUILD_TESTS)
  enable_testing()  # before the subdirectories: python/ adds its test too
endif()
add_subdirectory(src)
add_subdirectory(src/viewer)
add_subdirectory(python)
add_subdirectory(apps/tofsim)

# What a stage plugin builds against: the headers and their header-only dependencies. In the
# tree it is tofsim::plugin; installed, find_package(tofsim) gives the same target.
add_library(tofsim_plugin INTERFACE)
add_library(tofsim::plugin ALIAS tofsim_plugin)
target_include_directories(tofsim_plugin INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                                   $<INSTALL_INTERFACE:include>)
target_compile_features(tofsim_plugin INTERFACE cxx_std_20)
target_link_libraries(tofsim_plugin INTERFACE Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json TBB::tbb)
set_target_properties(tofsim_plugin PROPERTIES EXPORT_NAME plugin)
add_subdirectory(examples/plugin)

# cmake --install build --prefix PREFIX: the tofsim program, the headers, and the CMake
# package an out-of-tree plugin finds (docs/plugins.md).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS tofsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/tof DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS tofsim_plugin EXPORT tofsimTargets)
install(EXPORT tofsimTargets NAMESPACE tofsim:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tofsim)
configure_package_config_file(cmake/tofsimConfig.cmake.in ${PROJECT_BINARY_DIR}/tofsimConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tofsim)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/tofsimConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/tofsimConfig.cmake ${PROJECT_BINARY_DIR}/tofsimConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tofsim)

if(TOF_BUILD_TESTS)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(TOF_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(TOF_FUZZ)
  add_subdirectory(fuzz)
endif()
