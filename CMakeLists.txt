cmake_minimum_required(VERSION 3.22)
project(hexconform VERSION 0.1.0 LANGUAGES CXX C)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

option(HEXCONFORM_VIEWER "Build the GLFW/OpenGL viewer (needs libglfw3-dev)" ON)
option(HEXCONFORM_TESTS "Build the tests" ON)
option(HEXCONFORM_BENCH "Build the benchmarks (needs libbenchmark-dev)" ON)
option(HEXCONFORM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HEXCONFORM_FUZZ "Build libFuzzer targets (needs clang)" OFF)

if(HEXCONFORM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

add_compile_options(-Wall -Wextra)

find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(fmt REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

# TetGen (Debian libtet1.5-dev) ships no CMake config: a header and a library.
find_path(TETGEN_INCLUDE_DIR tetgen.h REQUIRED)
find_library(TETGEN_LIBRARY NAMES tet REQUIRED)
add_library(tetgen::tetgen UNKNOWN IMPORTED)
set_target_properties(tetgen::tetgen PROPERTIES IMPORTED_LOCATION ${TETGEN_LIBRARY}
  INTERFACE_INCLUDE_DIRECTORIES ${TETGEN_INCLUDE_DIR} INTERFACE_COMPILE_DEFINITIONS TETLIBRARY)

add_subdirectory(src)       # hexconform_core (mesh model, io, quality, check) and the CLI
add_subdirectory(mesher)    # hexconform_mesher: STL -> non-conformal hex-dominant mesh
add_subdirectory(convert)   # hexconform_convert: templates and conformal conversion

if(HEXCONFORM_VIEWER)
  find_package(glfw3 QUIET)
  find_package(OpenGL QUIET)
  if(glfw3_FOUND AND OpenGL_FOUND)
    add_subdirectory(viewer)
  else()
    message(STATUS "GLFW or OpenGL not found: the viewer is left out")
    set(HEXCONFORM_VIEWER OFF)
  endif()
endif()
add_subdirectory(src/cli)
if(HEXCONFORM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HEXCONFORM_FUZZ needs clang: configure with CXX=clang++ (bench/fuzz.sh does)")
  endif()
  add_subdirectory(tests/fuzz)  # libFuzzer targets for the readers (target "fuzzers")
endif()

if(HEXCONFORM_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(HEXCONFORM_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()
