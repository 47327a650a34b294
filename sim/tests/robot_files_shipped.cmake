# CTest model_export_shipped_<file>: the robot file shipped in data/robot/ must equal a fresh
# export byte for byte, so the files never drift from ExoskeletonModel (docs/robot-files.md).
#   cmake -DFRESH=<fresh export> -DSHIPPED=<data/robot/ copy> -P robot_files_shipped.cmake
if(NOT EXISTS "${SHIPPED}")
  message(FATAL_ERROR "${SHIPPED} is missing; regenerate the shipped robot files with\n"
    "  ./build/sim/phasesync-model-export --out data/robot --overwrite")
endif()
file(SHA256 "${FRESH}" fresh_hash)
file(SHA256 "${SHIPPED}" shipped_hash)
if(NOT fresh_hash STREQUAL shipped_hash)
  message(FATAL_ERROR "${SHIPPED} differs from a fresh export (${FRESH}): ExoskeletonModel or the "
    "exporter changed. Check the difference (diff ${FRESH} ${SHIPPED}), then regenerate with\n"
    "  ./build/sim/phasesync-model-export --out data/robot --overwrite\n"
    "and commit the new files with the change.")
endif()
message(STATUS "a fresh export equals the shipped ${SHIPPED}")
