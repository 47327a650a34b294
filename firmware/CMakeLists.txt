# Firmware path (docs/decisions.md, "Firmware path"): the flash-header generator, the firmware loop on the host, and the same
# loop built for a Cortex-M7 and run under QEMU (mps2-an500), compared step by step in CTest.
find_package(CLI11 CONFIG REQUIRED)

set(PHASESYNC_FIRMWARE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
set(PHASESYNC_GAIT_CSV "${PHASESYNC_DATA_DIR}/nominal_gait_fukuchi2018.csv")
set(PHASESYNC_FIRMWARE_POLICY "${PROJECT_SOURCE_DIR}/data/models/wfc_policy.safetensors")
set(PHASESYNC_FIRMWARE_RECONSTRUCTOR "${PHASESYNC_DATA_DIR}/models/joint_angle_reconstructor.safetensors")
set(generated "${CMAKE_CURRENT_BINARY_DIR}/generated")
file(MAKE_DIRECTORY "${generated}")

add_executable(phasesync-flash-header tools/phasesync_flash_header.cpp)
target_link_libraries(phasesync-flash-header PRIVATE phasesync::phasesync phasesync_project_options
  CLI11::CLI11)

# phasesync_flash_header(<out> <namespace> <scalar> <variants> <policy> <reconstructor>)
function(phasesync_flash_header out ns scalar variants policy reconstructor)
  set(args --scalar ${scalar} --namespace ${ns} --gait-csv "${PHASESYNC_GAIT_CSV}"
    --variants ${variants} --policy "${policy}" --out "${out}")
  set(deps phasesync-flash-header "${PHASESYNC_GAIT_CSV}" "${policy}")
  if(reconstructor)
    list(APPEND args --reconstructor "${reconstructor}")
    list(APPEND deps "${reconstructor}")
  endif()
  string(REGEX REPLACE "\\.hpp$" "_data.cpp" data "${out}")
  add_custom_command(OUTPUT "${out}" "${data}" COMMAND phasesync-flash-header ${args} DEPENDS ${deps}
    COMMENT "phasesync-flash-header -> ${out}" VERBATIM)
endfunction()

# The deployable data: the paper's 17-variant bank, the shipped WFC policy and the shipped
# reconstructor, in float.
phasesync_flash_header("${generated}/firmware_data.hpp" firmware_data float all
  "${PHASESYNC_FIRMWARE_POLICY}" "${PHASESYNC_FIRMWARE_RECONSTRUCTOR}")
# The values, compiled once per architecture.
add_library(phasesync_firmware_data_host OBJECT "${generated}/firmware_data_data.cpp")
target_include_directories(phasesync_firmware_data_host PRIVATE "${generated}")
target_link_libraries(phasesync_firmware_data_host PRIVATE phasesync::phasesync)

# The firmware loop on the host (x86, float): the reference the ARM run is compared with.
foreach(config 2 3)
  add_executable(firmware-loop-host-${config} host/main.cpp
    $<TARGET_OBJECTS:phasesync_firmware_data_host>)
  target_include_directories(firmware-loop-host-${config} PRIVATE src "${generated}")
  target_compile_definitions(firmware-loop-host-${config} PRIVATE
    PHASESYNC_FIRMWARE_CONFIG=${config})
  target_link_libraries(firmware-loop-host-${config} PRIVATE phasesync::phasesync
    phasesync_project_options)
endforeach()

# Generator and flash-view tests: a small bank subset, the test policy and the test
# reconstructor, in float and double; bit-identity against the file loaders.
if(PHASESYNC_BUILD_TESTS)
  set(test_policy "${PROJECT_SOURCE_DIR}/data/models/test_policy.safetensors")
  set(test_reconstructor "${PROJECT_SOURCE_DIR}/tests/data/test_reconstructor.safetensors")
  phasesync_flash_header("${generated}/flash_test_float.hpp" flash_test_float float "0,5,16"
    "${test_policy}" "${test_reconstructor}")
  phasesync_flash_header("${generated}/flash_test_double.hpp" flash_test_double double all
    "${test_policy}" "")
  # One --out writes two files; the tool names both.
  phasesync_add_expect_test(NAME flash_header_names_both_files EXIT 0 LABELS firmware
    MATCHES "wrote [^ ]*/announce\\.hpp and [^ ]*/announce_data\\.cpp \\(compile [^ ]*/announce_data\\.cpp into the firmware\\)"
    COMMAND phasesync-flash-header --gait-csv "${PHASESYNC_GAIT_CSV}" --variants 0
      --out "${generated}/announce.hpp")
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME flash_header_help_text COMMAND ${Python3_EXECUTABLE}
      ${PROJECT_SOURCE_DIR}/tools/check_help.py $<TARGET_FILE:phasesync-flash-header>)
    set_tests_properties(flash_header_help_text PROPERTIES LABELS firmware)
  endif()
  find_package(Catch2 2 REQUIRED)
  add_executable(phasesync_flash_tests tests/test_flash_data.cpp ${PROJECT_SOURCE_DIR}/tests/main.cpp
    "${generated}/flash_test_float_data.cpp" "${generated}/flash_test_double_data.cpp")
  target_include_directories(phasesync_flash_tests PRIVATE "${generated}" "${PROJECT_SOURCE_DIR}/tests")
  target_compile_definitions(phasesync_flash_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC
    PHASESYNC_DATA_DIR="${PHASESYNC_DATA_DIR}"
    PHASESYNC_TEST_POLICY="${test_policy}" PHASESYNC_TEST_RECONSTRUCTOR="${test_reconstructor}")
  target_link_libraries(phasesync_flash_tests PRIVATE phasesync::phasesync
    phasesync_project_options Catch2::Catch2)
  phasesync_discover_catch_tests(phasesync_flash_tests)

  # The generator refuses bad input with a message and writes nothing.
  add_test(NAME flash_header_rejects_bad_input COMMAND ${CMAKE_COMMAND}
    -DTOOL=$<TARGET_FILE:phasesync-flash-header> -DGAIT=${PHASESYNC_GAIT_CSV}
    -DPOLICY=${test_policy} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/bad_input
    -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/flash_header_bad_input.cmake)
endif()

# ---- The Cortex-M7 build (bare metal, hard float) and its QEMU test ---------------------------------
# The cross build does not depend on the host's build type or sanitizers, so scripts/test.sh builds
# and runs it once (in its Release tree) and turns it off in the sanitized Debug tree.
option(PHASESYNC_FIRMWARE_ARM "Cross-build the Cortex-M7 firmware and run it under QEMU" ON)
find_program(ARM_CXX arm-none-eabi-g++)
find_program(ARM_SIZE arm-none-eabi-size)
find_program(QEMU_ARM qemu-system-arm)
set(PHASESYNC_ARM_FLAGS -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb -O2 -std=c++17
  -fno-exceptions -fno-rtti -fno-threadsafe-statics -ffunction-sections -fdata-sections
  -Wall -Wextra -Wpedantic -Wdouble-promotion -Werror -fstack-usage
  -include alloca.h -DEIGEN_NO_IO -DEIGEN_NO_DEBUG)
if(ARM_CXX AND PHASESYNC_FIRMWARE_ARM)
  # The cross compiler is a custom command, so CMake scans no includes for it: the library's
  # headers are listed, or an incremental build would run a firmware built from old headers.
  file(GLOB_RECURSE phasesync_headers CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/include/phasesync/*.hpp")
  set(arm_data "${CMAKE_CURRENT_BINARY_DIR}/arm-data/firmware_data.o")
  add_custom_command(OUTPUT "${arm_data}"
    COMMAND ${CMAKE_COMMAND} -E make_directory "${CMAKE_CURRENT_BINARY_DIR}/arm-data"
    COMMAND ${ARM_CXX} ${PHASESYNC_ARM_FLAGS} -I${generated} -I${PROJECT_SOURCE_DIR}/include
      -isystem ${EIGEN3_INCLUDE_DIR} -c "${generated}/firmware_data_data.cpp" -o "${arm_data}"
    DEPENDS "${generated}/firmware_data.hpp" "${generated}/firmware_data_data.cpp"
      ${phasesync_headers}
    COMMENT "arm-none-eabi-g++: firmware data (Cortex-M7)" VERBATIM)
  foreach(config 1 2 3)
    set(dir "${CMAKE_CURRENT_BINARY_DIR}/arm-config${config}")
    set(elf "${dir}/firmware.elf")
    add_custom_command(OUTPUT "${elf}"
      COMMAND ${CMAKE_COMMAND} -E make_directory "${dir}"
      COMMAND ${CMAKE_COMMAND} -E chdir "${dir}" ${ARM_CXX} ${PHASESYNC_ARM_FLAGS}
        -DPHASESYNC_FIRMWARE_CONFIG=${config} -DPHASESYNC_FIRMWARE_TRAP_MALLOC=$<IF:$<EQUAL:${config},3>,1,0>
        -I${PHASESYNC_FIRMWARE_DIR}/src -I${PHASESYNC_FIRMWARE_DIR}/arm -I${generated}
        -I${PROJECT_SOURCE_DIR}/include -isystem ${EIGEN3_INCLUDE_DIR}
        ${PHASESYNC_FIRMWARE_DIR}/arm/startup.cpp ${PHASESYNC_FIRMWARE_DIR}/arm/main.cpp
        "${arm_data}" -nostartfiles -nodefaultlibs -T${PHASESYNC_FIRMWARE_DIR}/arm/mps2_an500.ld -Wl,--gc-sections
        -Wl,--wrap=malloc,--wrap=free,--wrap=calloc,--wrap=realloc,--wrap=_malloc_r,--wrap=_free_r
        -Wl,-Map=firmware.map -lm -lc_nano -lgcc -o "${elf}"
      DEPENDS "${generated}/firmware_data.hpp" "${arm_data}" ${PHASESYNC_FIRMWARE_DIR}/src/firmware_loop.hpp
        ${PHASESYNC_FIRMWARE_DIR}/arm/startup.cpp ${PHASESYNC_FIRMWARE_DIR}/arm/main.cpp
        ${PHASESYNC_FIRMWARE_DIR}/arm/semihosting.hpp ${PHASESYNC_FIRMWARE_DIR}/arm/mps2_an500.ld
        ${phasesync_headers}
      COMMENT "arm-none-eabi-g++: firmware configuration ${config} (Cortex-M7)" VERBATIM)
    add_custom_target(firmware-arm-${config} ALL DEPENDS "${elf}")
  endforeach()
endif()

# The CTest: runs configurations 2 and 3 under QEMU and compares every joint target with the host
# build. Where the toolchain or QEMU is missing it says so and is skipped; the test command
# ./scripts/test.sh installs both and fails on any skipped test.
foreach(config 2 3)
  if(NOT PHASESYNC_FIRMWARE_ARM)
    break()
  endif()
  add_test(NAME firmware_qemu_matches_host_${config} COMMAND ${CMAKE_COMMAND}
    -DQEMU=${QEMU_ARM} -DARM_CXX=${ARM_CXX}
    -DELF=${CMAKE_CURRENT_BINARY_DIR}/arm-config${config}/firmware.elf
    -DHOST=$<TARGET_FILE:firmware-loop-host-${config}>
    -DOUT=${CMAKE_CURRENT_BINARY_DIR}/arm-config${config}/qemu_output.txt
    -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/qemu_compare.cmake)
  set_tests_properties(firmware_qemu_matches_host_${config} PROPERTIES
    SKIP_REGULAR_EXPRESSION PHASESYNC_TEST_SKIPPED
    TIMEOUT 300 LABELS firmware)
endforeach()

if(PHASESYNC_BUILD_TESTS)
  # The include rule: no header outside io/ includes <fstream>, <iostream>, <filesystem>, <string>
  # or <memory>, and neither realtime.hpp nor the Cortex-M7 build pulls in anything from io/.
  # ARM_CXX is empty where the cross compiler is absent or off; the script then scans with CXX.
  # It runs after the firmware build, which generates firmware_data.hpp.
  set(include_rule_arm "")
  if(PHASESYNC_FIRMWARE_ARM AND ARM_CXX)
    set(include_rule_arm "${ARM_CXX}")
  endif()
  string(JOIN " " arm_flags_arg ${PHASESYNC_ARM_FLAGS})
  add_test(NAME realtime_umbrella_headers COMMAND ${CMAKE_COMMAND}
    -DCXX=${CMAKE_CXX_COMPILER} -DINCLUDE=${PROJECT_SOURCE_DIR}/include
    -DEIGEN=${EIGEN3_INCLUDE_DIR} -DFIRMWARE=${PHASESYNC_FIRMWARE_DIR} -DGENERATED=${generated}
    -DARM_CXX=${include_rule_arm} "-DARM_FLAGS=${arm_flags_arg}"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/realtime_headers.cmake)
endif()
