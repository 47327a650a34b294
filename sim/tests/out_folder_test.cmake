# What a tool that writes a run folder may replace (output_directory.hpp; docs/decisions.md,
# "What --overwrite may replace"). Runs one command, given after --, whose --out is DIR, through
# cmake/expect_output.cmake (exit code and message together):
#   cmake -DMODE=foreign -DDIR=<dir> -P out_folder_test.cmake -- <command> [args...]
#     DIR holds a user's files and no COMPLETE mark: the command (given --overwrite) must exit
#     1-125 with "not a phasesync run" and the files' names, and leave DIR byte for byte as it was.
#     -DUSER_DIR=<dir> puts the user's files there instead (a trainer's checkpoint folder under
#     its --out), and -DEXPECT_REGEX=<regex> replaces the expected refusal.
#   cmake -DMODE=foreign_staging -DDIR=<dir> ...
#     the same with the user's files in DIR.incomplete, the staging directory's name, and no DIR.
#   cmake -DMODE=replace -DDIR=<dir> ...
#     the command runs twice with exit 0; between the runs a stray file is added to the first
#     run's folder; the second run (given --overwrite) replaces the whole folder: its COMPLETE is
#     there, the stray file is not, and no DIR.incomplete or DIR.replaced is left.
cmake_minimum_required(VERSION 3.21)
set(_cmake_dir "${CMAKE_CURRENT_LIST_DIR}/../../cmake")
include("${_cmake_dir}/script_command.cmake")
if(NOT DIR OR NOT MODE)
  message(FATAL_ERROR "out_folder_test: MODE and DIR are required")
endif()

function(run_command exit regex)
  execute_process(COMMAND ${CMAKE_COMMAND} "-DEXPECT_EXIT=${exit}" "-DEXPECT_REGEX=${regex}"
                          -P "${_cmake_dir}/expect_output.cmake" -- ${cmd}
                  RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "out_folder_test: expected exit ${exit} and output '${regex}'")
  endif()
endfunction()

# The user's folder: two files, one in a subfolder, with bytes that must survive.
set(_notes "my notes, not a phasesync run\n")
set(_keep "0123456789\n")

if(MODE STREQUAL "foreign" OR MODE STREQUAL "foreign_staging")
  if(MODE STREQUAL "foreign_staging")
    set(USER_DIR "${DIR}.incomplete")
    set(EXPECT_REGEX "not a phasesync run or staging directory[^\n]*data/, notes\\.txt")
    set(_absent "${DIR}")
  else()
    if(NOT USER_DIR)
      set(USER_DIR "${DIR}")
    endif()
    if(NOT EXPECT_REGEX)
      set(EXPECT_REGEX "not a phasesync run[^\n]*data/, notes\\.txt \\(2 entries\\)")
    endif()
    set(_absent "${DIR}.incomplete")
  endif()
  file(REMOVE_RECURSE "${DIR}" "${DIR}.incomplete" "${DIR}.replaced")
  file(WRITE "${USER_DIR}/notes.txt" "${_notes}")
  file(WRITE "${USER_DIR}/data/keep.bin" "${_keep}")
  run_command(nonzero "${EXPECT_REGEX}")
  file(GLOB_RECURSE left RELATIVE "${USER_DIR}" "${USER_DIR}/*")
  list(SORT left)
  file(READ "${USER_DIR}/notes.txt" notes)
  file(READ "${USER_DIR}/data/keep.bin" keep)
  if(NOT left STREQUAL "data/keep.bin;notes.txt" OR NOT notes STREQUAL "${_notes}"
     OR NOT keep STREQUAL "${_keep}")
    message(FATAL_ERROR "out_folder_test: the user's files in ${USER_DIR} changed: '${left}'")
  endif()
  if(EXISTS "${_absent}")
    message(FATAL_ERROR "out_folder_test: a refused run left ${_absent}")
  endif()
elseif(MODE STREQUAL "replace")
  file(REMOVE_RECURSE "${DIR}" "${DIR}.incomplete" "${DIR}.replaced")
  run_command(0 "^")
  if(NOT EXISTS "${DIR}/COMPLETE")
    message(FATAL_ERROR "out_folder_test: the first run left no ${DIR}/COMPLETE")
  endif()
  file(WRITE "${DIR}/stray.txt" "from the first run's folder\n")
  run_command(0 "^")
  if(NOT EXISTS "${DIR}/COMPLETE" OR EXISTS "${DIR}/stray.txt")
    message(FATAL_ERROR "out_folder_test: the earlier run was not replaced as a whole")
  endif()
  if(EXISTS "${DIR}.incomplete" OR EXISTS "${DIR}.replaced")
    message(FATAL_ERROR "out_folder_test: the replacement left a staging or replaced folder")
  endif()
else()
  message(FATAL_ERROR "out_folder_test: MODE must be foreign, foreign_staging or replace")
endif()
