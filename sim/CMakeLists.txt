# Bullet reference simulator (issue 3): the static library phasesync_sim, its Catch2 tests and a
# raw physics benchmark. Bullet must be the double-precision build: CMake's FindBullet picks the
# single-precision libraries, so use pkg-config's bullet-float64 (it adds -DBT_USE_DOUBLE_PRECISION).
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
# Bullet's headers warn under -Wpedantic; mark them SYSTEM so -Werror builds stay clean.
get_target_property(PHASESYNC_BULLET_INCLUDES PkgConfig::BULLET64 INTERFACE_INCLUDE_DIRECTORIES)
set_target_properties(PkgConfig::BULLET64 PROPERTIES
  INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${PHASESYNC_BULLET_INCLUDES}")

option(PHASESYNC_BUILD_SIM_TESTS "Build the simulator's Catch2 tests" ON)

# Every sim/src/*.cpp except main.cpp (reserved for the command-line program) joins the library.
file(GLOB PHASESYNC_SIM_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
list(FILTER PHASESYNC_SIM_SOURCES EXCLUDE REGEX "/main\\.cpp$")
add_library(phasesync_sim STATIC ${PHASESYNC_SIM_SOURCES})
add_library(phasesync::sim ALIAS phasesync_sim)
target_include_directories(phasesync_sim PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
# The public headers do not include Bullet (ExoSim keeps its Bullet world behind a pointer), so
# Bullet is a private dependency; CMake still links it into consumers of the static library.
target_link_libraries(phasesync_sim PUBLIC phasesync::phasesync
  PRIVATE PkgConfig::BULLET64 phasesync_project_options)
target_compile_features(phasesync_sim PUBLIC cxx_std_17)

add_executable(phasesync_sim_bench_physics tools/bench_physics.cpp)
target_link_libraries(phasesync_sim_bench_physics PRIVATE phasesync_sim phasesync_project_options)

if(PHASESYNC_BUILD_SIM_TESTS)
  find_package(Catch2 2 REQUIRED)
  find_package(Threads REQUIRED)
  enable_testing()
  file(GLOB PHASESYNC_SIM_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.cpp")
  add_executable(phasesync_sim_tests tests/main.cpp ${PHASESYNC_SIM_TEST_SOURCES})
  target_link_libraries(phasesync_sim_tests PRIVATE phasesync_sim phasesync_project_options
    Catch2::Catch2 Threads::Threads)
  include(Catch)
  catch_discover_tests(phasesync_sim_tests)
endif()
