find_package(Catch2 2 REQUIRED)

# Every tests/test_*.cpp joins one Catch2 executable; tests/main.cpp holds the Catch2 main and the
# counting operator new used by the allocation tests.
file(GLOB PHASESYNC_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
add_executable(phasesync_tests main.cpp ${PHASESYNC_TEST_SOURCES})
target_link_libraries(phasesync_tests PRIVATE phasesync::phasesync phasesync_project_options
  Catch2::Catch2)
target_compile_definitions(phasesync_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC PHASESYNC_DATA_DIR="${PHASESYNC_DATA_DIR}"
  PHASESYNC_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

phasesync_discover_catch_tests(phasesync_tests)

include(consumer.cmake)
