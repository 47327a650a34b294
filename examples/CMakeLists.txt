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
set_tests_properties(example_01_kinematic_signal_test example_01_kinematic_signal_test_first_order
  example_01_kinematic_signal_test_backward example_02_firmware_loop PROPERTIES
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
  set_tests_properties(example_04_end_to_end example_04_end_to_end_harness PROPERTIES LABELS example
    TIMEOUT 120)
endif()
