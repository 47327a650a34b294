cmake_minimum_required(VERSION 3.21)
project(phasesync VERSION 0.1.0 DESCRIPTION "Human-clock-anchored gait reference synchronization"
        LANGUAGES CXX)

# Tests, examples, benchmarks and install rules default ON only for the top-level project, so that
# add_subdirectory() from a firmware tree builds nothing but the interface target.
option(PHASESYNC_BUILD_TESTS "Build the Catch2 test suite" ${PROJECT_IS_TOP_LEVEL})
option(PHASESYNC_BUILD_EXAMPLES "Build the examples (needs CLI11)" ${PROJECT_IS_TOP_LEVEL})
option(PHASESYNC_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(PHASESYNC_BUILD_SIM "Build the Bullet simulator" ${PROJECT_IS_TOP_LEVEL})
# MuJoCo (Debian libmujoco-dev 2.2.2, find_package(mujoco)): the simulator's second physics
# engine and the round trip of the exported robot files (docs/robot-files.md).
option(PHASESYNC_WITH_MUJOCO "Build the simulator's MuJoCo parts (needs libmujoco-dev)" ON)
option(PHASESYNC_BUILD_FIRMWARE
  "Build the flash-header tool, the firmware loop and (with arm-none-eabi-g++) its Cortex-M7 build"
  ${PROJECT_IS_TOP_LEVEL})
option(PHASESYNC_INSTALL "Generate install rules" ${PROJECT_IS_TOP_LEVEL})
option(PHASESYNC_WERROR "Treat warnings as errors in project targets" OFF)
set(PHASESYNC_SANITIZE "" CACHE STRING "Sanitizers for tests/examples, e.g. address,undefined")

include(GNUInstallDirs)
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/phasesync_testing.cmake)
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
  # GCC's -Wmaybe-uninitialized gives false positives under the sanitizers' instrumentation (seen
  # in libstdc++'s <regex> via Catch2 at -O1); it stays a warning there and an error in the
  # uninstrumented Release build, which checks the same code.
  target_compile_options(phasesync_project_options INTERFACE -fsanitize=${PHASESYNC_SANITIZE}
    -fno-omit-frame-pointer -fno-sanitize-recover=all -Wno-error=maybe-uninitialized)
  target_link_options(phasesync_project_options INTERFACE -fsanitize=${PHASESYNC_SANITIZE})
endif()

# The host's own instruction set (AVX2/FMA and wider on x86-64) for the programs whose speed users
# wait on: the simulator and everything linking it (trainer, Python module, sim tests) and the
# benchmarks. Off by default: such binaries do not run on an older CPU, and a package must.
# Every translation unit of one program gets the same flags (phasesync_sim passes them on), since
# Eigen's fixed-size types change alignment with the instruction set. Fused multiply-adds change
# the rounding of the actor's sums: the simulator's results then match the portable build within
# the tolerance of docs/results.md, not bit for bit (docs/decisions.md).
option(PHASESYNC_NATIVE "Compile the simulator, its users and the benchmarks with -march=native" OFF)
add_library(phasesync_native_options INTERFACE)
if(PHASESYNC_NATIVE)
  target_compile_options(phasesync_native_options INTERFACE -march=native)
endif()

set(PHASESYNC_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/data")

# Install and export (after nlohmann/json): the config package and the pkg-config file go under the
# architecture-independent DATADIR, since the library is header-only.
if(PHASESYNC_INSTALL)
  include(CMakePackageConfigHelpers)
  set(PHASESYNC_CMAKE_INSTALL_DIR "${CMAKE_INSTALL_DATADIR}/cmake/phasesync" CACHE STRING
      "Install directory of phasesyncConfig.cmake, relative to the prefix")
  set(PHASESYNC_PKGCONFIG_INSTALL_DIR "${CMAKE_INSTALL_DATADIR}/pkgconfig" CACHE STRING
      "Install directory of phasesync.pc, relative to the prefix")
  set(PHASESYNC_DATA_INSTALL_DIR "${CMAKE_INSTALL_DATADIR}/phasesync/data")

  install(TARGETS phasesync EXPORT phasesyncTargets)
  install(DIRECTORY include/ DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
  install(EXPORT phasesyncTargets NAMESPACE phasesync:: DESTINATION "${PHASESYNC_CMAKE_INSTALL_DIR}")

  configure_package_config_file(cmake/phasesyncConfig.cmake.in
    "${PROJECT_BINARY_DIR}/phasesyncConfig.cmake"
    INSTALL_DESTINATION "${PHASESYNC_CMAKE_INSTALL_DIR}"
    PATH_VARS CMAKE_INSTALL_INCLUDEDIR PHASESYNC_DATA_INSTALL_DIR)
  write_basic_package_version_file("${PROJECT_BINARY_DIR}/phasesyncConfigVersion.cmake"
    COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
  install(FILES "${PROJECT_BINARY_DIR}/phasesyncConfig.cmake"
    "${PROJECT_BINARY_DIR}/phasesyncConfigVersion.cmake"
    DESTINATION "${PHASESYNC_CMAKE_INSTALL_DIR}")

  # The .pc file finds its prefix from its own location (${pcfiledir}), so it stays right when the
  # install is relocated with `cmake --install --prefix`, just as the CMake config does.
  if(IS_ABSOLUTE "${PHASESYNC_PKGCONFIG_INSTALL_DIR}")
    set(PHASESYNC_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
  else()
    file(RELATIVE_PATH PHASESYNC_PC_UP "/prefix/${PHASESYNC_PKGCONFIG_INSTALL_DIR}" "/prefix")
    string(REGEX REPLACE "/$" "" PHASESYNC_PC_UP "${PHASESYNC_PC_UP}")
    set(PHASESYNC_PC_PREFIX "\${pcfiledir}/${PHASESYNC_PC_UP}")
  endif()
  if(IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
    set(PHASESYNC_PC_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
  else()
    set(PHASESYNC_PC_INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
  endif()
  configure_file(cmake/phasesync.pc.in "${PROJECT_BINARY_DIR}/phasesync.pc" @ONLY)
  install(FILES "${PROJECT_BINARY_DIR}/phasesync.pc" DESTINATION "${PHASESYNC_PKGCONFIG_INSTALL_DIR}")

  if(EXISTS "${PHASESYNC_DATA_DIR}")
    install(DIRECTORY "${PHASESYNC_DATA_DIR}/" DESTINATION "${PHASESYNC_DATA_INSTALL_DIR}")
  endif()
endif()

# Examples, the simulator and the benchmarks register CTest smoke tests of their own, so CTest is
# enabled for the top-level project whatever PHASESYNC_BUILD_TESTS says.
if(PROJECT_IS_TOP_LEVEL)
  enable_testing()
endif()
if(PHASESYNC_BUILD_TESTS)
  add_subdirectory(tests)
endif()
# The simulator comes before the examples: example 04 links it when it is built.
if(PHASESYNC_BUILD_SIM)
  add_subdirectory(sim)
endif()
if(PHASESYNC_BUILD_EXAMPLES AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/examples/CMakeLists.txt")
  add_subdirectory(examples)
endif()
# The Python module `phasesync` (docs/python.md): pybind11 over the library, the batched
# synchronizer and the simulator's WalkEnv. Off by default (it needs pybind11-dev and python3-dev).
option(PHASESYNC_BUILD_PYTHON "Build the pybind11 Python module" OFF)
if(PHASESYNC_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(PHASESYNC_BUILD_FIRMWARE)
  add_subdirectory(firmware)
endif()
option(PHASESYNC_BUILD_TRAINER "Build the libtorch PPO trainer" OFF)
if(PHASESYNC_BUILD_TRAINER)
  add_subdirectory(train)
endif()
if(PHASESYNC_BUILD_BENCHMARKS AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()
