# Examples (README "Examples", examples/README.md). Each registers itself as a CTest test with
# short options; the programs check their own results and exit non-zero when a check fails.
find_package(CLI11 CONFIG REQUIRED)

foreach(example 01_kinematic_signal_test 02_firmware_loop)
  add_executable(${example} ${example}.cpp)
  target_link_libraries(${example} PRIVATE phasesync::phasesync phasesync_project_options
    CLI11::CLI11)
  target_compile_definitions(${example} PRIVATE PHASESYNC_DATA_DIR="${PHASESYNC_DATA_DIR}")
endforeach()

# 01: the paper's scenario (offset 0.2 cycle, cadence step at 10 s, 100 ms robot delay so RRC
# drifts), shortened to 20 s; then a first-order robot with no steady lag, where HCA must still be
# best.
add_test(NAME example_01_kinematic_signal_test
  COMMAND 01_kinematic_signal_test --duration 20 --steady-window 5)
add_test(NAME example_01_kinematic_signal_test_first_order
  COMMAND 01_kinematic_signal_test --duration 20 --steady-window 5 --lag-model first-order)
add_test(NAME example_01_kinematic_signal_test_backward
  COMMAND 01_kinematic_signal_test --duration 20 --steady-window 5 --offset -0.2
          --lag-model lowpass)
add_test(NAME example_02_firmware_loop COMMAND 02_firmware_loop --duration 20)
# The ends of --duration's range: every scripted event, the injected fault included, is inside
# the shortest run.
add_test(NAME example_02_firmware_loop_shortest COMMAND 02_firmware_loop --duration 12)
add_test(NAME example_02_firmware_loop_longest COMMAND 02_firmware_loop --duration 3600)
set_tests_properties(example_01_kinematic_signal_test example_01_kinematic_signal_test_first_order
  example_01_kinematic_signal_test_backward example_02_firmware_loop
  example_02_firmware_loop_shortest example_02_firmware_loop_longest PROPERTIES
  LABELS example TIMEOUT 60)

# 03: the human-phase estimator against the true clock (docs/human-phase.md), a time-based estimate, and HCA
# fed with the estimated vs the true phase.
add_executable(03_human_phase_estimator 03_human_phase_estimator.cpp)
target_link_libraries(03_human_phase_estimator PRIVATE phasesync::phasesync
  phasesync_project_options CLI11::CLI11)
target_compile_definitions(03_human_phase_estimator PRIVATE
  PHASESYNC_DATA_DIR="${PHASESYNC_DATA_DIR}")
add_test(NAME example_03_human_phase_estimator COMMAND 03_human_phase_estimator --segment 12)
set_tests_properties(example_03_human_phase_estimator PROPERTIES LABELS example TIMEOUT 60)

# 04: the end-to-end chain IMU -> reconstruction -> phi_h -> HCA -> policy -> exoskeleton.
# Needs the simulator (its kinematic human, IMU model and Bullet exoskeleton) and the shipped
# reconstructor weights.
if(TARGET phasesync_sim)
  add_executable(04_end_to_end 04_end_to_end.cpp)
  target_link_libraries(04_end_to_end PRIVATE phasesync_sim phasesync_project_options CLI11::CLI11)
  add_test(NAME example_04_end_to_end COMMAND 04_end_to_end --duration 20)
  add_test(NAME example_04_end_to_end_harness COMMAND 04_end_to_end --duration 20 --harness)
  # --duration's range ends: 20 s above (the shortest whose checks pass) and 300 s; below the
  # range the program says what it needs. The 300 s run takes 5 s of CPU in Release and about
  # 400 s in the sanitized Debug build (20 s: 26 s), so that build runs the 20 s end only.
  set(PHASESYNC_EXAMPLE_04_TESTS example_04_end_to_end example_04_end_to_end_harness)
  if(NOT CMAKE_BUILD_TYPE STREQUAL "Debug")
    add_test(NAME example_04_end_to_end_longest COMMAND 04_end_to_end --duration 300)
    list(APPEND PHASESYNC_EXAMPLE_04_TESTS example_04_end_to_end_longest)
  endif()
  phasesync_add_expect_test(NAME example_04_end_to_end_too_short EXIT nonzero LABELS example
    MATCHES "--duration: Value 10 not in range 20.000000 to 300.000000"
    COMMAND 04_end_to_end --duration 10)
  set_tests_properties(${PHASESYNC_EXAMPLE_04_TESTS} PROPERTIES LABELS example TIMEOUT 120)
endif()

# --help of every example: a description, a typed placeholder and a default inside its range for
# each option (tools/check_help.py).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(PHASESYNC_EXAMPLES 01_kinematic_signal_test 02_firmware_loop 03_human_phase_estimator)
  if(TARGET 04_end_to_end)
    list(APPEND PHASESYNC_EXAMPLES 04_end_to_end)
  endif()
  foreach(example ${PHASESYNC_EXAMPLES})
    add_test(NAME example_${example}_help_text COMMAND ${Python3_EXECUTABLE}
      ${PROJECT_SOURCE_DIR}/tools/check_help.py $<TARGET_FILE:${example}>)
    set_tests_properties(example_${example}_help_text PROPERTIES LABELS example)
  endforeach()
endif()
