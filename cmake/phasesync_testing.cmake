# Test helpers shared by every CMakeLists.txt of the project.
#
# phasesync_add_expect_test(NAME <name> EXIT <code|nonzero> MATCHES <regex>
#                           [WORKING_DIRECTORY <dir>] [SKIP_RETURN_CODE <code>] [LABELS <label>...]
#                           [FIXTURES_REQUIRED <fixture>...] COMMAND <command> [args...])
# A test that passes only when the command exits with EXIT *and* its output (stdout + stderr)
# matches MATCHES (cmake/expect_output.cmake). Use it for every bad-input test: a pass regex alone
# ignores the exit code, and WILL_FAIL alone ignores the message. A test that must show a result
# uses it too, with EXIT 0. SKIP_RETURN_CODE: the command's exit code for a missing precondition
# (CTest then reports the test as skipped, through SKIP_REGULAR_EXPRESSION, and ./scripts/test.sh
# fails on it).
set(PHASESYNC_EXPECT_OUTPUT_SCRIPT "${CMAKE_CURRENT_LIST_DIR}/expect_output.cmake")
set(PHASESYNC_CHECK_DISCOVERY_SCRIPT "${CMAKE_CURRENT_LIST_DIR}/check_catch_discovery.cmake")

function(phasesync_add_expect_test)
  cmake_parse_arguments(PARSE_ARGV 0 arg "" "NAME;EXIT;MATCHES;WORKING_DIRECTORY;SKIP_RETURN_CODE"
    "LABELS;FIXTURES_REQUIRED;COMMAND")
  if(NOT arg_NAME OR "${arg_EXIT}" STREQUAL "" OR NOT arg_MATCHES OR NOT arg_COMMAND)
    message(FATAL_ERROR "phasesync_add_expect_test: NAME, EXIT, MATCHES and COMMAND are required")
  endif()
  set(workdir "${arg_WORKING_DIRECTORY}")
  if(NOT workdir)
    set(workdir "${CMAKE_CURRENT_BINARY_DIR}")
  endif()
  # A target name as the command resolves to its file, as add_test(COMMAND) does.
  list(GET arg_COMMAND 0 program)
  list(REMOVE_AT arg_COMMAND 0)
  if(TARGET ${program})
    set(program "$<TARGET_FILE:${program}>")
  endif()
  set(skip "")
  if(NOT "${arg_SKIP_RETURN_CODE}" STREQUAL "")
    set(skip "-DEXPECT_SKIP_CODE=${arg_SKIP_RETURN_CODE}")
  endif()
  add_test(NAME ${arg_NAME} COMMAND ${CMAKE_COMMAND} "-DEXPECT_EXIT=${arg_EXIT}"
    "-DEXPECT_REGEX=${arg_MATCHES}" "-DEXPECT_WORKDIR=${workdir}" ${skip}
    -P ${PHASESYNC_EXPECT_OUTPUT_SCRIPT} -- ${program} ${arg_COMMAND})
  if(skip)
    set_tests_properties(${arg_NAME} PROPERTIES SKIP_REGULAR_EXPRESSION PHASESYNC_TEST_SKIPPED)
  endif()
  if(arg_LABELS)
    set_tests_properties(${arg_NAME} PROPERTIES LABELS "${arg_LABELS}")
  endif()
  if(arg_FIXTURES_REQUIRED)
    set_tests_properties(${arg_NAME} PROPERTIES FIXTURES_REQUIRED "${arg_FIXTURES_REQUIRED}")
  endif()
endfunction()

# phasesync_discover_catch_tests(<target>)
# catch_discover_tests with guards, so that no CTest entry passes without running assertions:
# - `--warn NoTests`: an entry whose name matches no test case fails (Catch2 2.13 exits 0 then);
#   the project's main (tests/support/catch_main.hpp) also turns on NoAssertions, since Catch2 2.13
#   takes only one --warn on its command line;
# - a test <target>_discovery that fails when CTest's entries for the binary differ from the
# binary's own --list-test-names-only (cmake/check_catch_discovery.cmake), e.g. when a name holds a
# `;`, which CMake splits into pieces.
function(phasesync_discover_catch_tests target)
  include(Catch)
  catch_discover_tests(${target} EXTRA_ARGS --warn NoTests)
  add_test(NAME ${target}_discovery COMMAND ${CMAKE_COMMAND}
    "-DEXECUTABLE=$<TARGET_FILE:${target}>" "-DBUILD_DIR=${CMAKE_BINARY_DIR}"
    "-DCTEST=${CMAKE_CTEST_COMMAND}" -P ${PHASESYNC_CHECK_DISCOVERY_SCRIPT})
endfunction()
