cmake_minimum_required(VERSION 3.25)
project(orilla VERSION 0.1.0 LANGUAGES CXX)

# orilla: a C++20/CUDA SPH simulator and headless renderer. Every dependency comes from the
# system's packages (scripts/demo and scripts/test install them on Debian); nothing is downloaded
# at build time.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ORILLA_BUILD_TESTS "Build the GoogleTest suite" ON)
# Device code is compiled without fused multiply-add by default, so that it performs the same
# float operations as the CPU backend (which has no FMA on the x86-64 baseline): CPU/GPU parity
# then holds to rounding of sqrt/pow only. ON trades that for speed (docs/BENCHMARKS.md).
option(ORILLA_CUDA_FMAD "Let nvcc contract multiply-adds into FMA instructions" OFF)
# The host code's target CPU for a local build, e.g. -DORILLA_MARCH=native (AVX2/AVX-512 where the
# machine has them). Empty (the default) keeps the portable x86-64 baseline that CI and packages
# use. Results stay bit-identical either way: contraction is off (-ffp-contract=off below), so
# wider vectors perform the same float operations.
set(ORILLA_MARCH "" CACHE STRING "Host -march for a local build (empty: portable)")
set(ORILLA_WITH_CUDA "AUTO" CACHE STRING "Build the CUDA backend: AUTO (when nvcc is found), ON, OFF")
set_property(CACHE ORILLA_WITH_CUDA PROPERTY STRINGS AUTO ON OFF)

# --- CUDA: detected, never required --------------------------------------------------------
set(ORILLA_CUDA_ENABLED OFF)
if(NOT ORILLA_WITH_CUDA STREQUAL "OFF")
  include(CheckLanguage)
  if(NOT CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 90)  # Hopper (H100/H200); override with -DCMAKE_CUDA_ARCHITECTURES
    endif()
    enable_language(CUDA)
    set(CMAKE_CUDA_STANDARD 20)
    set(CMAKE_CUDA_STANDARD_REQUIRED ON)
    if(NOT DEFINED CMAKE_CUDA20_STANDARD_COMPILE_OPTION)
      # CMake < 3.26 does not know nvcc's C++20 flag (nvcc >= 12 supports -std=c++20).
      set(CMAKE_CUDA20_STANDARD_COMPILE_OPTION "-std=c++20")
      set(CMAKE_CUDA20_EXTENSION_COMPILE_OPTION "-std=c++20")
    endif()
    find_package(CUDAToolkit REQUIRED)
    set(ORILLA_CUDA_ENABLED ON)
    message(STATUS "orilla: CUDA backend ON (architectures ${CMAKE_CUDA_ARCHITECTURES})")
  elseif(ORILLA_WITH_CUDA STREQUAL "ON")
    message(FATAL_ERROR "ORILLA_WITH_CUDA=ON but no CUDA compiler was found")
  else()
    message(STATUS "orilla: no CUDA compiler found: CPU backend only")
  endif()
endif()

# --- dependencies from the system ----------------------------------------------------------
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)
# Mesh import (sim/mesh/): Debian's libassimp-dev.
find_package(assimp 5 REQUIRED)

# Warnings and optimisation shared by every target.
add_library(orilla_options INTERFACE)
target_compile_options(orilla_options INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wno-unused-parameter>
  $<$<COMPILE_LANGUAGE:CUDA>:--extended-lambda --expt-relaxed-constexpr -Xcompiler=-Wall>)
# A choice enum reaches JSON by its name (EnumNames, sim/core/enum_names.h), never as the number
# nlohmann-json would write by default: that is a compile error (nlohmann-json >= 3.11).
target_compile_definitions(orilla_options INTERFACE JSON_DISABLE_ENUM_SERIALIZATION=1)
if(ORILLA_CUDA_FMAD)
  target_compile_options(orilla_options INTERFACE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=true>)
else()
  target_compile_options(orilla_options INTERFACE $<$<COMPILE_LANGUAGE:CUDA>:--fmad=false>)
endif()
# Bit-identical CPU results need the same floating-point operations whatever the compiler sees:
# no fast-math, no FMA contraction differences between the CPU and the reference. The kernel
# sources compile as CUDA in a CUDA build, and their CPU backend is host code that nvcc hands to
# the host compiler: it gets the flag too (else an ORILLA_MARCH with FMA would let GCC contract
# the CPU backend's sums and part it from the device code, built with --fmad=false).
target_compile_options(orilla_options INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off>
                       $<$<COMPILE_LANGUAGE:CUDA>:-Xcompiler=-ffp-contract=off>)
if(ORILLA_MARCH)
  target_compile_options(orilla_options INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-march=${ORILLA_MARCH}>
                         $<$<COMPILE_LANGUAGE:CUDA>:-Xcompiler=-march=${ORILLA_MARCH}>)
endif()
target_include_directories(orilla_options INTERFACE ${PROJECT_SOURCE_DIR})
if(ORILLA_CUDA_ENABLED)
  target_compile_definitions(orilla_options INTERFACE ORILLA_WITH_CUDA=1)
endif()

include(cmake/kernel_sources.cmake)
add_subdirectory(sim)
add_subdirectory(render)
add_subdirectory(app)
if(ORILLA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
