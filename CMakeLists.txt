cmake_minimum_required(VERSION 3.25)
project(dlsm VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(DLSM_WERROR "Treat warnings as errors" OFF)
option(DLSM_BUILD_TESTS "Build the test suite" ON)
option(DLSM_BUILD_BENCH "Build Google Benchmark micro-benchmarks" ON)
option(DLSM_NATIVE "Compile for the build machine's CPU only (-march=native: one kernel; for experiments, not portable)" OFF)
option(DLSM_BUILD_FUZZERS "Build the libFuzzer fuzzers in fuzz/ (clang; instruments everything with ASan + UBSan)" OFF)

if(DLSM_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DLSM_BUILD_FUZZERS needs clang (libFuzzer), e.g. cmake --preset fuzz")
  endif()
  # Coverage instrumentation and sanitizers for every target, so the library is fuzzed, not only the harness.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

if(DLSM_NATIVE)
  add_compile_options(-march=native)
endif()
# One rounding for every kernel target and every build (ARCHITECTURE.md "Kernels and rounding"): no fused
# multiply-add contraction anywhere (GCC contracts by default in C++, Clang within expressions), so the
# SSE2, AVX2 and AVX-512 kernels, and a -march=native build, compute the same IEEE operations.
# DLSM_FP_CONTRACT=fast is for measuring what contraction would gain; it gives other results per kernel.
set(DLSM_FP_CONTRACT "off" CACHE STRING "Floating-point contraction (-ffp-contract): off (the same result on every kernel) or fast")
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-ffp-contract=${DLSM_FP_CONTRACT})
endif()

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nanoflann REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# Open MPI (libopenmpi-dev): `mpirun -np P dlsm run | bench | sweep` (src/dlsm/core/ranks.*, the only file
# that calls MPI). On when found; off in the sanitizer presets (Open MPI's own allocations are reported as
# leaks).
find_package(MPI QUIET COMPONENTS C)
set(DLSM_MPI_DEFAULT OFF)
if(MPI_C_FOUND AND NOT DLSM_BUILD_FUZZERS)
  set(DLSM_MPI_DEFAULT ON)
endif()
option(DLSM_MPI "Build with MPI (mpirun -np P dlsm run | bench | sweep)" ${DLSM_MPI_DEFAULT})
if(DLSM_MPI AND NOT MPI_C_FOUND)
  message(FATAL_ERROR "DLSM_MPI needs MPI (apt-get install libopenmpi-dev openmpi-bin)")
endif()

# HDF5 (checkpoints). With MPI, the parallel library of Debian's libhdf5-openmpi-dev when it is installed:
# every rank of a distributed run then writes its own rows of one checkpoint file (io/checkpoint.cpp);
# without it rank 0 writes the whole file.
if(DLSM_MPI)
  set(HDF5_PREFER_PARALLEL TRUE)
endif()
find_package(HDF5 REQUIRED COMPONENTS C)
set(DLSM_HDF5_PARALLEL OFF)
if(DLSM_MPI AND HDF5_IS_PARALLEL)
  set(DLSM_HDF5_PARALLEL ON)
endif()
message(STATUS "dlsm: MPI ${DLSM_MPI}, parallel HDF5 checkpoints ${DLSM_HDF5_PARALLEL}")
# Google Highway (libhwy-dev): runtime dispatch of the kernels (src/dlsm/kernels/targets.cpp).
find_package(hwy CONFIG QUIET)
if(NOT hwy_FOUND)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(HWY REQUIRED IMPORTED_TARGET libhwy)
  add_library(hwy::hwy ALIAS PkgConfig::HWY)
endif()

add_library(dlsm_warnings INTERFACE)
target_compile_options(dlsm_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
                                               $<$<BOOL:${DLSM_WERROR}>:-Werror>)
# GCC and Clang note that 64-byte vectors (kernels/simd.hpp) change the ABI on targets without AVX-512; they
# are only passed between always-inline functions, never across a library boundary.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(dlsm_warnings INTERFACE -Wno-psabi)
endif()

# The Python module (python/, pybind11 from Debian's pybind11-dev): on when pybind11 and Python's headers are
# found; its libraries are then built as position-independent code.
find_package(Python 3 COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG QUIET)
endif()
set(DLSM_PYTHON_DEFAULT OFF)
if(pybind11_FOUND AND NOT DLSM_BUILD_FUZZERS)
  set(DLSM_PYTHON_DEFAULT ON)
endif()
option(DLSM_PYTHON "Build the Python module dlsm (python/)" ${DLSM_PYTHON_DEFAULT})
if(DLSM_PYTHON AND NOT pybind11_FOUND)
  message(FATAL_ERROR "DLSM_PYTHON needs pybind11 and Python 3 headers (apt-get install pybind11-dev python3-dev)")
endif()

add_subdirectory(src)
add_subdirectory(apps/dlsm)
if(DLSM_PYTHON)
  set_target_properties(dlsm_core dlsm_joints dlsm_analysis dlsm_lib PROPERTIES POSITION_INDEPENDENT_CODE ON)
  add_subdirectory(python)
endif()

if(DLSM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(DLSM_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
# STREAM-style triad (bench/stream_triad.cpp): the machine's memory bandwidth, for docs/PERFORMANCE.md.
if(NOT DLSM_BUILD_FUZZERS)
  add_executable(stream_triad bench/stream_triad.cpp)
  target_link_libraries(stream_triad PRIVATE OpenMP::OpenMP_CXX dlsm_warnings)
endif()
if(DLSM_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
