# A stand-alone project that consumes phasesync the way a firmware tree would. Driven by the CTest
# jobs in tests/consumer.cmake; it can also be configured by hand:
#   cmake -S tests/consumer -B /tmp/c -DCMAKE_PREFIX_PATH=<prefix>            # installed package
#         [-DPHASESYNC_CONSUMER_EXPECT_PREFIX=<prefix>]  # check its paths point there
#   cmake -S tests/consumer -B /tmp/c -DPHASESYNC_CONSUMER_MODE=subdirectory \
#         -DPHASESYNC_SOURCE_DIR=<phasesync checkout>                         # add_subdirectory
cmake_minimum_required(VERSION 3.21)
project(phasesync_consumer LANGUAGES CXX)

set(PHASESYNC_CONSUMER_MODE "installed" CACHE STRING "How to get phasesync: installed or subdirectory")
set_property(CACHE PHASESYNC_CONSUMER_MODE PROPERTY STRINGS installed subdirectory)
get_filename_component(_phasesync_default_source "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
set(PHASESYNC_SOURCE_DIR "${_phasesync_default_source}" CACHE PATH
    "phasesync source tree for PHASESYNC_CONSUMER_MODE=subdirectory")
option(PHASESYNC_CONSUMER_NO_EXCEPTIONS "Build with -fno-exceptions -fno-rtti" OFF)

if(PHASESYNC_CONSUMER_MODE STREQUAL "installed")
  find_package(phasesync 0.1 CONFIG REQUIRED)
  message(STATUS "phasesync ${phasesync_VERSION} from ${phasesync_DIR}")
  # The package's paths must point into the prefix it was installed to (not into Eigen's, whose
  # config resets PACKAGE_PREFIX_DIR): PHASESYNC_CONSUMER_EXPECT_PREFIX is that prefix.
  if(PHASESYNC_CONSUMER_EXPECT_PREFIX)
    file(REAL_PATH "${PHASESYNC_CONSUMER_EXPECT_PREFIX}" _prefix)
    foreach(_check "PHASESYNC_INCLUDE_DIR|include" "PHASESYNC_DATA_DIR|share/phasesync/data")
      string(REPLACE "|" ";" _check "${_check}")
      list(GET _check 0 _var)
      list(GET _check 1 _sub)
      file(REAL_PATH "${${_var}}" _got)
      if(NOT _got STREQUAL "${_prefix}/${_sub}")
        message(FATAL_ERROR "${_var} is '${${_var}}', not ${_prefix}/${_sub}")
      endif()
    endforeach()
    message(STATUS "PHASESYNC_INCLUDE_DIR and PHASESYNC_DATA_DIR are inside ${_prefix}")
  endif()
elseif(PHASESYNC_CONSUMER_MODE STREQUAL "subdirectory")
  add_subdirectory("${PHASESYNC_SOURCE_DIR}" phasesync)
  # As a subproject phasesync must add nothing but its interface target: no tests, examples,
  # benchmarks or simulator (no subdirectories at all) and no install rules.
  if(TARGET phasesync_tests)
    message(FATAL_ERROR "add_subdirectory(phasesync) built its test suite")
  endif()
  get_property(_phasesync_subdirs DIRECTORY "${PHASESYNC_SOURCE_DIR}" PROPERTY SUBDIRECTORIES)
  if(_phasesync_subdirs)
    message(FATAL_ERROR "add_subdirectory(phasesync) added subdirectories: ${_phasesync_subdirs}")
  endif()
  if(PHASESYNC_BUILD_TESTS OR PHASESYNC_BUILD_EXAMPLES OR PHASESYNC_BUILD_BENCHMARKS
     OR PHASESYNC_BUILD_SIM OR PHASESYNC_INSTALL)
    message(FATAL_ERROR "phasesync options default ON as a subproject")
  endif()
else()
  message(FATAL_ERROR "PHASESYNC_CONSUMER_MODE must be installed or subdirectory, "
                      "not '${PHASESYNC_CONSUMER_MODE}'")
endif()

if(NOT TARGET phasesync::phasesync)
  message(FATAL_ERROR "phasesync::phasesync is not defined")
endif()

add_executable(phasesync_consumer main.cpp)
target_link_libraries(phasesync_consumer PRIVATE phasesync::phasesync)
# A consumer holding itself to -Werror must not be broken by phasesync's headers.
target_compile_options(phasesync_consumer PRIVATE -Wall -Wextra -Wpedantic -Werror)
if(PHASESYNC_CONSUMER_NO_EXCEPTIONS)
  target_compile_options(phasesync_consumer PRIVATE -fno-exceptions -fno-rtti)
endif()

enable_testing()
add_test(NAME phasesync_consumer COMMAND phasesync_consumer)

# The README's C++ quick start, exactly as printed: the code blocks the README marks
# `<!-- readme-test: file main.cpp -->`, joined in order, built against the installed package and
# run on the installed gait file.
if(PHASESYNC_CONSUMER_MODE STREQUAL "installed")
  file(READ "${PHASESYNC_SOURCE_DIR}/README.md" readme)
  set(marker "<!-- readme-test: file main.cpp -->\n```cpp\n")
  set(quickstart "")
  while(TRUE)
    string(FIND "${readme}" "${marker}" start)
    if(start EQUAL -1)
      break()
    endif()
    string(LENGTH "${marker}" marker_length)
    math(EXPR start "${start} + ${marker_length}")
    string(SUBSTRING "${readme}" ${start} -1 readme)
    string(FIND "${readme}" "\n```" end)
    math(EXPR end "${end} + 1")
    string(SUBSTRING "${readme}" 0 ${end} block)
    string(APPEND quickstart "${block}")
    string(SUBSTRING "${readme}" ${end} -1 readme)
  endwhile()
  if(NOT quickstart MATCHES "int main")
    message(FATAL_ERROR "README.md: no complete quick start (readme-test: file main.cpp blocks)")
  endif()
  file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/readme_quickstart.cpp" "${quickstart}")
  add_executable(phasesync_consumer_quickstart "${CMAKE_CURRENT_BINARY_DIR}/readme_quickstart.cpp")
  target_link_libraries(phasesync_consumer_quickstart PRIVATE phasesync::phasesync)
  target_compile_options(phasesync_consumer_quickstart PRIVATE -Wall -Wextra -Wpedantic -Werror)
  # Exit code and output together (the project's test helper, cmake/phasesync_testing.cmake).
  include("${CMAKE_CURRENT_SOURCE_DIR}/../../cmake/phasesync_testing.cmake")
  phasesync_add_expect_test(NAME phasesync_consumer_quickstart EXIT 0
    MATCHES "e_h = [+-][0-9.]+ cycle after 10 s"
    COMMAND phasesync_consumer_quickstart "${PHASESYNC_DATA_DIR}/nominal_gait_fukuchi2018.csv")
endif()
