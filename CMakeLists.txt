cmake_minimum_required(VERSION 3.21)
project(phasesync VERSION 0.1.0 DESCRIPTION "Human-clock-anchored gait reference synchronization"
        LANGUAGES CXX)

# Tests, examples, benchmarks and install rules default ON only for the top-level project, so that
# add_subdirectory() from a firmware tree builds nothing but the interface target.
option(PHASESYNC_BUILD_TESTS "Build the Catch2 test suite" ${PROJECT_IS_TOP_LEVEL})
option(PHASESYNC_BUILD_EXAMPLES "Build the examples (needs CLI11)" ${PROJECT_IS_TOP_LEVEL})
option(PHASESYNC_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(PHASESYNC_INSTALL "Generate install rules" ${PROJECT_IS_TOP_LEVEL})
option(PHASESYNC_WERROR "Treat warnings as errors in project targets" OFF)
set(PHASESYNC_SANITIZE "" CACHE STRING "Sanitizers for tests/examples, e.g. address,undefined")

include(GNUInstallDirs)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_library(phasesync INTERFACE)
add_library(phasesync::phasesync ALIAS phasesync)
target_include_directories(phasesync INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(phasesync INTERFACE Eigen3::Eigen)
target_compile_features(phasesync INTERFACE cxx_std_17)

# Warning and sanitizer flags for the project's own programs (never propagated to consumers).
add_library(phasesync_project_options INTERFACE)
target_compile_options(phasesync_project_options INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${PHASESYNC_WERROR}>:-Werror>)
if(PHASESYNC_SANITIZE)
  target_compile_options(phasesync_project_options INTERFACE -fsanitize=${PHASESYNC_SANITIZE}
    -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(phasesync_project_options INTERFACE -fsanitize=${PHASESYNC_SANITIZE})
endif()

set(PHASESYNC_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")

if(PHASESYNC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PHASESYNC_BUILD_EXAMPLES AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/examples/CMakeLists.txt")
  add_subdirectory(examples)
endif()
if(PHASESYNC_BUILD_BENCHMARKS AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()
