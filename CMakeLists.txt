cmake_minimum_required(VERSION 3.20)
project(pelletcal VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(PELLETCAL_WERROR "Treat warnings as errors" OFF)
option(PELLETCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PELLETCAL_BUILD_TESTS "Build the test suite" ON)
option(PELLETCAL_BUILD_BENCHMARKS "Build the benchmarks in experiments/bench" ON)

include(cmake/warnings.cmake)

# libFuzzer builds of the fuzz targets (fuzz/README.md): clang, every target instrumented.
set(PELLETCAL_FUZZ "" CACHE STRING "libfuzzer: build fuzz/ for libFuzzer (needs clang)")
if(PELLETCAL_FUZZ STREQUAL "libfuzzer")
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
include(GNUInstallDirs)  # install layout (cmake/PelletcalInstall.cmake)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)
find_package(GSL REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(ZLIB REQUIRED)  # CRC-32 of the HDF5 files the program writes (cli/hdf5_stamp.h)
find_package(CLI11 QUIET)
find_package(tomlplusplus QUIET)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)  # threads inside one DEM run (core/src/partition.h)

# Optimised but with asserts available; -ffp-contract=off keeps results identical across
# compilers that would otherwise fuse multiply-adds differently (determinism tests rely on it).
add_compile_options(-ffp-contract=off)

add_subdirectory(core/base)  # pelletcal_base: shared utilities, used by every module
add_subdirectory(core)
add_subdirectory(doe)
add_subdirectory(fit)
add_subdirectory(optimize)
add_subdirectory(optimize/calibration)
add_subdirectory(cli)

if(PELLETCAL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(PELLETCAL_BUILD_BENCHMARKS)
  add_subdirectory(experiments/bench)
endif()
add_subdirectory(fuzz)  # corpus replay under ctest, or libFuzzer binaries
include(cmake/PelletcalInstall.cmake)
