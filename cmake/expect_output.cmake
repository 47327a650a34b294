# Runs one command and checks its exit code and its output together (a bad-input test must fail
# when the tool exits 0, and when its message changes). Called by phasesync_add_expect_test
# (cmake/phasesync_testing.cmake):
#   cmake -DEXPECT_EXIT=<code|nonzero> -DEXPECT_REGEX=<regex> [-DEXPECT_WORKDIR=<dir>]
#         [-DEXPECT_SKIP_CODE=<code>] -P expect_output.cmake -- <command> [args...]
# `nonzero` accepts any exit code from 1 to 125; a signal, or a sanitizer report, always fails.
# EXPECT_SKIP_CODE: the command's "precondition missing" exit code. The script then prints
# PHASESYNC_TEST_SKIPPED, which the test's SKIP_REGULAR_EXPRESSION turns into a skip (a script
# cannot choose its own exit code before CMake 3.29's cmake_language(EXIT); Debian 12 has 3.25).
cmake_minimum_required(VERSION 3.21)
include("${CMAKE_CURRENT_LIST_DIR}/script_command.cmake")
if(NOT DEFINED EXPECT_EXIT OR NOT DEFINED EXPECT_REGEX)
  message(FATAL_ERROR "expect_output: EXPECT_EXIT and EXPECT_REGEX are required")
endif()
if(NOT EXPECT_WORKDIR)
  set(EXPECT_WORKDIR "${CMAKE_CURRENT_BINARY_DIR}")
endif()

execute_process(COMMAND ${cmd} WORKING_DIRECTORY "${EXPECT_WORKDIR}" RESULT_VARIABLE rc
  OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(output "${out}${err}")
message("${output}")

if(NOT rc MATCHES "^[0-9]+$")
  message(FATAL_ERROR "expect_output: the command did not exit normally: ${rc}")
endif()
if(DEFINED EXPECT_SKIP_CODE AND rc EQUAL EXPECT_SKIP_CODE)
  message(FATAL_ERROR "PHASESYNC_TEST_SKIPPED: exit ${rc}, a precondition is missing")
endif()
if(output MATCHES "AddressSanitizer|LeakSanitizer|runtime error:")
  message(FATAL_ERROR "expect_output: a sanitizer reported an error")
endif()
if(EXPECT_EXIT STREQUAL "nonzero")
  if(rc EQUAL 0 OR rc GREATER 125)
    message(FATAL_ERROR "expect_output: exit code ${rc}, expected a refusal (1-125)")
  endif()
elseif(NOT rc EQUAL EXPECT_EXIT)
  message(FATAL_ERROR "expect_output: exit code ${rc}, expected ${EXPECT_EXIT}")
endif()
if(NOT output MATCHES "${EXPECT_REGEX}")
  message(FATAL_ERROR "expect_output: the output does not match: ${EXPECT_REGEX}")
endif()
