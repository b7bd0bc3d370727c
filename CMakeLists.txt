cmake_minimum_required(VERSION 3.22)
# LLVM 14's CMake config (pulled in by Halide) needs C enabled.
project(gjp VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# compile_commands.json in every build folder, for clangd and clang-tidy.
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if (NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif ()

option(GJP_BUILD_TESTS "Build the GoogleTest suites" ON)
option(GJP_WITH_OPENCL "Emit host-opencl variants" ON)
option(GJP_WITH_CUDA "Emit host-cuda variants (GPU schedule; run where a CUDA GPU is lent)" OFF)
# OFF: raw files only (the GPU kit, scripts/gpu-kit.sh: no OpenImageIO where it runs).
option(GJP_WITH_OPENIMAGEIO "Read and write TIFF, EXR and PNG files through OpenImageIO" ON)
option(GJP_WITH_MPI "gjp project, backproject and reconstruct split their work over mpirun's ranks (where MPI is found)" ON)
option(GJP_SANITIZE "Build the runtime, tools and tests with ASan and UBSan" OFF)
option(GJP_FUZZ "Build the libFuzzer targets (clang only, tests/fuzz)" OFF)
# ON from pyproject.toml (pip install .): the extension gjp._gjp (python/).
option(GJP_PYTHON "Build the Python extension module" OFF)

find_package(Halide 14 REQUIRED)
find_package(OpenCL REQUIRED)
# OpenImageIO through pkg-config: Debian's CMake config for it names OpenCV's
# include directory, which its -dev package does not pull in.
find_package(PkgConfig REQUIRED)
if (GJP_WITH_OPENIMAGEIO)
  pkg_check_modules(OpenImageIO REQUIRED IMPORTED_TARGET OpenImageIO)
endif ()
# FDK's ramp filter (runtime/src/ramp_filter.cpp): single-precision FFTW.
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenMP REQUIRED)

# The kinds and constants that generators and runtime share (common/gjp/).
add_library(gjp_common INTERFACE)
target_include_directories(gjp_common INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/common>)
# One set of warnings for all of the project's own code, generators included;
# CI makes them errors (GJP_WERROR).
option(GJP_WERROR "Treat compiler warnings as errors" OFF)
add_library(gjp_warnings INTERFACE)
target_compile_options(gjp_warnings INTERFACE -Wall -Wextra $<$<BOOL:${GJP_WERROR}>:-Werror>)

include(cmake/GjpVariants.cmake)

# MPI for gjp's ranks (tools/gjp/ranks.h) and their test (tests/cli/mpi.sh).
if (GJP_WITH_MPI)
  find_package(MPI COMPONENTS CXX)
endif ()
add_subdirectory(generators)
add_subdirectory(variants)
# GJP_SANITIZE: everything added from here on (runtime, tools, tests) is
# instrumented; the Halide generator and the AOT pipelines above are not.
if (GJP_SANITIZE)
  set(gjp_sanitize_flags -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  add_compile_options(${gjp_sanitize_flags})
  add_link_options(${gjp_sanitize_flags})
endif ()
add_subdirectory(runtime)
add_subdirectory(tools)
if (GJP_PYTHON)
  add_subdirectory(python)
endif ()
if (GJP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif ()
include(cmake/GjpInstall.cmake)
