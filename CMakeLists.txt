cmake_minimum_required(VERSION 3.25)
project(cadmate VERSION 0.1.0 LANGUAGES CXX)

# CADMATE engine: batch rollout scoring for RL of CAD assembly models (see README.md).
# Every dependency is a Debian 12 package; nothing is downloaded at build time.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CADMATE_CUDA "Build the CUDA kernels when a CUDA toolkit is found" ON)
option(CADMATE_TESTS "Build the GoogleTest suite" ON)
option(CADMATE_BENCH "Build the Google Benchmark programs" ON)
option(CADMATE_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(CADMATE_SANITIZE "Build everything with ASan+UBSan" OFF)

# --- CUDA: optional, auto-detected ------------------------------------------------------
set(CADMATE_HAVE_CUDA OFF)
if(CADMATE_CUDA)
  if(NOT CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    set(CADMATE_HAVE_CUDA ON)
  endif()
endif()
message(STATUS "CADMATE: CUDA toolkit ${CADMATE_HAVE_CUDA} (kernels arrive with the CUDA issue; the CPU engine is complete without them)")

# --- dependencies (Debian packages) -----------------------------------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(TBB REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(embree 3 REQUIRED)
find_package(Threads REQUIRED)
# Headless rendering (SPEC 8): OSMesa (Mesa's software OpenGL, no display) and libpng.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(PNG REQUIRED)

if(CADMATE_FUZZ)
  # The engine itself is instrumented for coverage and sanitizers, not just the harness.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CADMATE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# --- the engine library: everything under host/ but the CLI ------------------------------
file(GLOB_RECURSE CADMATE_ENGINE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/host/*.cpp)
list(FILTER CADMATE_ENGINE_SOURCES EXCLUDE REGEX "/host/cli/")
add_library(cadmate_engine STATIC ${CADMATE_ENGINE_SOURCES})
target_include_directories(cadmate_engine PUBLIC ${PROJECT_SOURCE_DIR}/host)
target_compile_options(cadmate_engine PRIVATE -Wall -Wextra)
target_compile_definitions(cadmate_engine PUBLIC
  CADMATE_VERSION="${PROJECT_VERSION}"
  $<$<BOOL:${CADMATE_HAVE_CUDA}>:CADMATE_HAVE_CUDA_TOOLKIT=1>)
target_link_libraries(cadmate_engine PUBLIC
  Eigen3::Eigen nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt TBB::tbb
  tinyobjloader::tinyobjloader embree Threads::Threads)
target_link_libraries(cadmate_engine PUBLIC PkgConfig::OSMESA PNG::PNG)

# --- the CLI ------------------------------------------------------------------------------
file(GLOB CADMATE_CLI_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/host/cli/*.cpp)
add_executable(cadmate ${CADMATE_CLI_SOURCES})
target_link_libraries(cadmate PRIVATE cadmate_engine CLI11::CLI11)
target_compile_options(cadmate PRIVATE -Wall -Wextra)

# --- tests ---------------------------------------------------------------------------------
if(CADMATE_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB CADMATE_TEST_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/*.cpp)
  add_executable(cadmate_tests ${CADMATE_TEST_SOURCES})
  target_link_libraries(cadmate_tests PRIVATE cadmate_engine GTest::gtest GTest::gtest_main)
  target_compile_definitions(cadmate_tests PRIVATE
    CADMATE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CADMATE_REAL_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data/real"
    CADMATE_CLI_PATH="$<TARGET_FILE:cadmate>")
  add_dependencies(cadmate_tests cadmate)
  include(GoogleTest)
  gtest_discover_tests(cadmate_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endif()

# --- benchmarks ----------------------------------------------------------------------------
if(CADMATE_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB CADMATE_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cpp)
  foreach(src ${CADMATE_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE cadmate_engine benchmark::benchmark)
  endforeach()
endif()

# --- fuzzing (clang + libFuzzer) -------------------------------------------------------------
if(CADMATE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CADMATE_FUZZ=ON needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  file(GLOB CADMATE_FUZZ_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/fuzz/*.cpp)
  foreach(src ${CADMATE_FUZZ_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE cadmate_engine)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  endforeach()
endif()
