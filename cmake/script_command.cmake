# The command a `cmake -P` test script is given after "--" (cmake -D... -P script.cmake -- <command>
# [args...]), as the list `cmd`; fails when there is none. Included by expect_output.cmake and
# sim/tests/out_folder_test.cmake.
set(cmd "")
set(_after_separator FALSE)
math(EXPR _last "${CMAKE_ARGC} - 1")
foreach(_i RANGE 1 ${_last})
  if(_after_separator)
    list(APPEND cmd "${CMAKE_ARGV${_i}}")
  elseif("${CMAKE_ARGV${_i}}" STREQUAL "--")
    set(_after_separator TRUE)
  endif()
endforeach()
if(NOT cmd)
  message(FATAL_ERROR "${CMAKE_SCRIPT_MODE_FILE}: no command after --")
endif()
