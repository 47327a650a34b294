# Test helpers shared by every CMakeLists.txt of the project.
#
# phasesync_add_expect_test(NAME <name> EXIT <code|nonzero> MATCHES <regex>
#                           [WORKING_DIRECTORY <dir>] [LABELS <label>...]
#                           [FIXTURES_REQUIRED <fixture>...] COMMAND <command> [args...])
# A test that passes only when the command exits with EXIT *and* its output (stdout + stderr)
# matches MATCHES (cmake/expect_output.cmake). Use it for every bad-input test: a pass regex alone
# ignores the exit code, and WILL_FAIL alone ignores the message.
set(PHASESYNC_EXPECT_OUTPUT_SCRIPT "${CMAKE_CURRENT_LIST_DIR}/expect_output.cmake")

function(phasesync_add_expect_test)
  cmake_parse_arguments(PARSE_ARGV 0 arg "" "NAME;EXIT;MATCHES;WORKING_DIRECTORY"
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
  add_test(NAME ${arg_NAME} COMMAND ${CMAKE_COMMAND} "-DEXPECT_EXIT=${arg_EXIT}"
    "-DEXPECT_REGEX=${arg_MATCHES}" "-DEXPECT_WORKDIR=${workdir}"
    -P ${PHASESYNC_EXPECT_OUTPUT_SCRIPT} -- ${program} ${arg_COMMAND})
  if(arg_LABELS)
    set_tests_properties(${arg_NAME} PROPERTIES LABELS "${arg_LABELS}")
  endif()
  if(arg_FIXTURES_REQUIRED)
    set_tests_properties(${arg_NAME} PROPERTIES FIXTURES_REQUIRED "${arg_FIXTURES_REQUIRED}")
  endif()
endfunction()
