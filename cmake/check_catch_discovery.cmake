# Fails when CTest's entries for one Catch2 binary differ from the binary's own test list, so that a
# test case cannot silently drop out of CTest (phasesync_discover_catch_tests,
# cmake/phasesync_testing.cmake):
#   cmake -DEXECUTABLE=<test binary> -DBUILD_DIR=<top build dir> -DCTEST=<ctest>
#         -P check_catch_discovery.cmake
# CMake lists split at `;` and group at `[ ]`, so names are compared with those characters
# encoded; a name that holds a `;` is an error of its own (CMake would split it into pieces).
cmake_minimum_required(VERSION 3.21)

function(encode_name in out)
  string(REPLACE "[" "<lb>" s "${in}")
  string(REPLACE "]" "<rb>" s "${s}")
  set(${out} "${s}" PARENT_SCOPE)
endfunction()

# The binary's own list, one name per line.
execute_process(COMMAND "${EXECUTABLE}" --list-test-names-only OUTPUT_VARIABLE listed
  RESULT_VARIABLE rc)
if(NOT rc MATCHES "^[0-9]+$")
  message(FATAL_ERROR "${EXECUTABLE} --list-test-names-only did not exit normally: ${rc}")
endif()
if(listed MATCHES ";")
  string(REGEX MATCH "[^\n]*;[^\n]*" bad "${listed}")
  message(FATAL_ERROR "a test name holds ';', which CMake splits into pieces: ${bad}")
endif()
encode_name("${listed}" listed)
string(REPLACE "\r" "" listed "${listed}")
string(REPLACE "\n" ";" listed "${listed}")
list(FILTER listed EXCLUDE REGEX "^$")

# CTest's entries whose command runs this binary; the Catch2 spec (argument 1) is the name with
# `,`, `[` and `]` escaped by a backslash.
execute_process(COMMAND "${CTEST}" --test-dir "${BUILD_DIR}" -N --show-only=json-v1
  OUTPUT_VARIABLE json RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "ctest -N --show-only=json-v1 failed: ${rc}")
endif()
string(JSON n_tests LENGTH "${json}" tests)
set(registered "")
math(EXPR last "${n_tests} - 1")
foreach(i RANGE 0 ${last})
  string(JSON n_args ERROR_VARIABLE no_command LENGTH "${json}" tests ${i} command)
  if(no_command OR n_args LESS 2)
    continue()
  endif()
  string(JSON program GET "${json}" tests ${i} command 0)
  if(NOT program STREQUAL EXECUTABLE)
    continue()
  endif()
  string(JSON spec GET "${json}" tests ${i} command 1)
  foreach(c "," "[" "]")
    string(REPLACE "\\${c}" "${c}" spec "${spec}")
  endforeach()
  encode_name("${spec}" spec)
  list(APPEND registered "${spec}")
endforeach()

list(LENGTH listed n_listed)
list(LENGTH registered n_registered)
set(missing ${listed})
list(REMOVE_ITEM missing ${registered})
set(extra ${registered})
list(REMOVE_ITEM extra ${listed})
if(NOT n_listed EQUAL n_registered OR missing OR extra)
  string(REPLACE ";" "\n  " missing "${missing}")
  string(REPLACE ";" "\n  " extra "${extra}")
  message(FATAL_ERROR "${EXECUTABLE}: the binary lists ${n_listed} tests, CTest runs "
    "${n_registered}.\nNot in CTest:\n  ${missing}\nIn CTest but not a test of the binary:\n"
    "  ${extra}")
endif()
message("${EXECUTABLE}: ${n_listed} tests, each registered once in CTest")
