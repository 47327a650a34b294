# The include rule of the library (docs/architecture.md, "The library's layers"): only
# include/phasesync/io/ reads or writes files. Fails if
#  1. a header outside io/ (the forwarding headers below excepted) includes <fstream>, <iostream>,
#     <filesystem>, <string> or <memory>;
#  2. phasesync/realtime.hpp pulls in (the compiler's dependency output, -M) a header from io/ or
#     one that includes any of those five;
#  3. the Cortex-M7 firmware (firmware/arm/main.cpp, configuration 3, the whole chain) depends on
#     any header from io/ (the dependency output of ARM_CXX with the firmware's flags, or of the host
#     compiler when the cross compiler is absent, as in the sanitized Debug tree).
# -DCXX= host compiler, -DINCLUDE= include/, -DEIGEN=, -DFIRMWARE= firmware/, -DGENERATED= the
# folder of the generated firmware_data.hpp, -DARM_CXX= (may be empty), -DARM_FLAGS= (one string).
set(forbidden "fstream|iostream|filesystem|string|memory")
set(forbidden_text "<fstream>, <iostream>, <filesystem>, <string> or <memory>")
# Old include paths kept for one release; each holds only an #include of its new home in io/.
set(forwarding_headers
  detail/csv_reader.hpp
  imu_recording.hpp
  joint_angle_reconstructor.hpp
  motion_bank_io.hpp
  motion_family_io.hpp
  nominal_gait.hpp
  recurrent_actor.hpp
  safetensors.hpp)

# 1. Every header outside io/.
file(GLOB_RECURSE all_headers RELATIVE "${INCLUDE}/phasesync" "${INCLUDE}/phasesync/*.hpp")
set(checked 0)
foreach(h ${all_headers})
  if(h MATCHES "^io/")
    continue()
  endif()
  list(FIND forwarding_headers "${h}" is_forwarding)
  if(NOT is_forwarding EQUAL -1)
    file(STRINGS "${INCLUDE}/phasesync/${h}" includes REGEX "^#include")
    if(NOT includes MATCHES "^#include \"phasesync/io/[^\"]*\"$")
      message(FATAL_ERROR "phasesync/${h} is listed as a forwarding header but holds ${includes}")
    endif()
    continue()
  endif()
  file(STRINGS "${INCLUDE}/phasesync/${h}" bad REGEX "^[ \t]*#[ \t]*include[ \t]*<(${forbidden})>")
  if(bad)
    message(FATAL_ERROR "phasesync/${h} is outside phasesync/io/ but has ${bad}: file access and "
      "heap-owning types belong in phasesync/io/")
  endif()
  math(EXPR checked "${checked} + 1")
endforeach()
if(checked LESS 20)
  message(FATAL_ERROR "found only ${checked} headers outside io/ under ${INCLUDE}/phasesync")
endif()

# Runs a dependency scan (-M or -MM), fails when it fails, finds fewer than 10 phasesync headers
# or any header from io/, and returns the phasesync headers in `out`.
function(phasesync_scan what out)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE deps ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what}: dependency scan failed: ${err}")
  endif()
  string(REGEX MATCHALL "[^ \\\\\n]*/phasesync/[^ \\\\\n]*\\.hpp" headers "${deps}")
  list(REMOVE_DUPLICATES headers)
  list(LENGTH headers count)
  if(count LESS 10)
    message(FATAL_ERROR "${what}: found only ${count} phasesync headers in ${deps}")
  endif()
  foreach(h ${headers})
    if(h MATCHES "/phasesync/io/")
      message(FATAL_ERROR "${what} includes ${h} from phasesync/io/")
    endif()
  endforeach()
  set(${out} "${headers}" PARENT_SCOPE)
endfunction()

# 2. realtime.hpp's closure: nothing from io/, none of the five headers.
phasesync_scan("realtime.hpp" headers ${CXX} -std=c++17 -M -x c++ -I${INCLUDE} -isystem ${EIGEN}
  ${INCLUDE}/phasesync/realtime.hpp)
list(LENGTH headers count)
foreach(h ${headers})
  file(STRINGS "${h}" bad REGEX "^[ \t]*#[ \t]*include[ \t]*<(${forbidden})>")
  if(bad)
    message(FATAL_ERROR "${h} (pulled in by realtime.hpp) has ${bad}")
  endif()
endforeach()

# 3. The Cortex-M7 build's closure: nothing from io/.
if(NOT EXISTS "${GENERATED}/firmware_data.hpp")
  message(FATAL_ERROR "${GENERATED}/firmware_data.hpp is missing: build the firmware first")
endif()
if(ARM_CXX)
  separate_arguments(arm_flags UNIX_COMMAND "${ARM_FLAGS}")
  set(fw_cxx ${ARM_CXX} ${arm_flags})
  set(fw_what "arm-none-eabi-g++")
else()
  set(fw_cxx ${CXX} -std=c++17)
  set(fw_what "the host compiler (no cross compiler found)")
endif()
phasesync_scan("the Cortex-M7 build (firmware/arm/main.cpp, scanned with ${fw_what})" fw_headers
  ${fw_cxx} -MM -DPHASESYNC_FIRMWARE_CONFIG=3 -I${FIRMWARE}/src -I${FIRMWARE}/arm -I${GENERATED}
  -I${INCLUDE} -isystem ${EIGEN} ${FIRMWARE}/arm/main.cpp)
list(LENGTH fw_headers fw_count)

message("${checked} headers outside io/ include none of ${forbidden_text}; realtime.hpp pulls in "
  "${count} phasesync headers and the Cortex-M7 build ${fw_count} (scanned with ${fw_what}), none "
  "from io/")
