# Runs a firmware ELF under qemu-system-arm (mps2-an500, semihosting) and compares its output with
# the host build of the same loop. Skipped (it prints PHASESYNC_TEST_SKIPPED, the test's
# SKIP_REGULAR_EXPRESSION) when the toolchain or QEMU is missing: ./scripts/test.sh installs both
# and fails on any skipped test.
set(missing "")
if(NOT ARM_CXX)
  list(APPEND missing "arm-none-eabi-g++ (gcc-arm-none-eabi, libnewlib-arm-none-eabi, libstdc++-arm-none-eabi-dev)")
endif()
if(NOT QEMU)
  list(APPEND missing "qemu-system-arm")
endif()
if(missing)
  string(REPLACE ";" ", " text "${missing}")
  message(FATAL_ERROR "PHASESYNC_TEST_SKIPPED: firmware test: missing ${text}; "
    "./scripts/install-deps.sh installs them")
endif()
if(NOT EXISTS "${ELF}")
  message(FATAL_ERROR "firmware test: ${ELF} was not built")
endif()
execute_process(
  COMMAND ${QEMU} -M mps2-an500 -nographic -monitor none -serial none
          -semihosting-config enable=on,target=native -kernel ${ELF}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 240)
file(WRITE "${OUT}" "${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "firmware test: QEMU run exited with ${rc}; output in ${OUT}")
endif()
execute_process(COMMAND ${HOST} --compare ${OUT} RESULT_VARIABLE cmp)
if(NOT cmp EQUAL 0)
  message(FATAL_ERROR "firmware test: ARM and host outputs differ (see above)")
endif()
