# The libtorch trainers: the PPO trainer phasesync-train (docs/training.md) and the reconstructor's
# phasesync-train-recon. Optional: the top-level option PHASESYNC_BUILD_TRAINER (OFF by default)
# adds this directory. Needs Debian's libtorch-dev
# (find_package(Torch) from /usr/lib/x86_64-linux-gnu/cmake/Torch) and the simulator library.
if(NOT TARGET phasesync_sim)
  message(FATAL_ERROR "PHASESYNC_BUILD_TRAINER needs the simulator: configure with PHASESYNC_BUILD_SIM=ON")
endif()
find_package(Torch REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED)  # libtorch's and oneDNN's own (libgomp); the trainer sets its threads
find_package(CLI11 CONFIG REQUIRED)

# What both trainers share (common/).
add_library(phasesync_train_common STATIC common/process_setup.cpp)
target_link_libraries(phasesync_train_common PRIVATE phasesync_project_options)
target_compile_features(phasesync_train_common PUBLIC cxx_std_17)

# Torch's headers are not -Wpedantic/-Wextra clean: include them as SYSTEM headers so -Werror
# builds of the trainer's own code stay clean.
get_target_property(PHASESYNC_TORCH_INCLUDES torch INTERFACE_INCLUDE_DIRECTORIES)
if(PHASESYNC_TORCH_INCLUDES)
  set_target_properties(torch PROPERTIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES
    "${PHASESYNC_TORCH_INCLUDES}")
endif()

# phasesync-train's parts, laid out as rsl_rl's (docs/architecture.md, "train/"), in one library
# that the binary and the tests in tests/ link.
add_library(phasesync_train_ppo STATIC
  modules/gemm.cpp modules/mlp.cpp modules/gru_sequence.cpp modules/gru_kernels.cpp
  modules/actor_critic.cpp storage/rollout_storage.cpp algorithms/ppo.cpp
  runners/on_policy_runner.cpp runners/checkpoint.cpp runners/training_log.cpp
  export/policy_export.cpp train_options.cpp distributed/process_group.cpp)
# The GRU step kernels' loops vectorize only without trapping math (gru_kernels.cpp says why).
set_source_files_properties(modules/gru_kernels.cpp PROPERTIES COMPILE_OPTIONS "-fno-trapping-math")
target_link_libraries(phasesync_train_ppo PUBLIC phasesync_sim torch CLI11::CLI11 Threads::Threads
  OpenMP::OpenMP_CXX ${CMAKE_DL_LIBS} phasesync_train_common PRIVATE phasesync_project_options)
target_compile_definitions(phasesync_train_ppo PRIVATE
  PHASESYNC_TRAIN_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_compile_features(phasesync_train_ppo PUBLIC cxx_std_17)

add_executable(phasesync-train phasesync_train.cpp)
target_link_libraries(phasesync-train PRIVATE phasesync_train_ppo phasesync_project_options)

# Bad values are refused with the option and the allowed range (exit code and message together),
# and --help describes every option (tools/check_help.py).
phasesync_add_expect_test(NAME trainer_rejects_negative_lr EXIT nonzero LABELS trainer
  MATCHES "--lr: expected a number in \\(0, 1\\], got '-1'"
  COMMAND phasesync-train --lr -1 --out "${CMAKE_CURRENT_BINARY_DIR}/bad_lr")
phasesync_add_expect_test(NAME trainer_rejects_zero_iterations EXIT nonzero LABELS trainer
  MATCHES "--iterations: Value 0 not in range 1 to 100000000"
  COMMAND phasesync-train --iterations 0 --out "${CMAKE_CURRENT_BINARY_DIR}/bad_iterations")
phasesync_add_expect_test(NAME trainer_rejects_unknown_curriculum EXIT nonzero LABELS trainer
  MATCHES "--curriculum: [^\n]*wfc[^\n]*acc"
  COMMAND phasesync-train --curriculum xyz --out "${CMAKE_CURRENT_BINARY_DIR}/bad_curriculum")
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  foreach(program phasesync-train phasesync-train-recon)
    add_test(NAME ${program}_help_text COMMAND ${Python3_EXECUTABLE}
      ${PROJECT_SOURCE_DIR}/tools/check_help.py $<TARGET_FILE:${program}>)
    set_tests_properties(${program}_help_text PROPERTIES LABELS trainer)
  endforeach()
endif()

# Smoke training for CI: a few environments, a small network, 3 iterations; the program checks
# that the losses are finite and that the exported safetensors actor reproduces the libtorch actor
# (it exits non-zero otherwise); trainer_smoke_outputs then checks the run's files.
add_test(NAME trainer_smoke
  COMMAND phasesync-train --smoke --out "${CMAKE_CURRENT_BINARY_DIR}/smoke" --fresh
    --phase-shift-prob 1 --phase-shift-min 0.10 --phase-shift-max 0.30 --cadence-step-prob 1
    --derating-prob 1 --high-cadence-prob 0.5)
set_tests_properties(trainer_smoke PROPERTIES LABELS trainer TIMEOUT 600 FIXTURES_SETUP trainer_smoke_run
  ENVIRONMENT "MALLOC_MMAP_THRESHOLD_=1073741824;MALLOC_TRIM_THRESHOLD_=4294967296;MALLOC_TOP_PAD_=268435456")
# The tests of the trainer's parts (tests/, each a program that exits non-zero on a failure).
function(phasesync_train_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE phasesync_train_ppo phasesync_project_options)
endfunction()
# The GRU kernels' activations, and the GRU sequence's and the MLP's hand-written backwards against
# torch's modules under autograd: in double to a relative 1e-10, in float to 1e-4.
phasesync_train_test(phasesync_train_gru_products_test tests/gru_products_test.cpp)
add_test(NAME trainer_gru_backward COMMAND phasesync_train_gru_products_test)
set_tests_properties(trainer_gru_backward PROPERTIES LABELS trainer TIMEOUT 120)
# The export on a network with O(1) outputs and a non-trivial normalizer reproduces libtorch.
phasesync_train_test(phasesync_train_policy_export_test tests/policy_export_test.cpp)
add_test(NAME trainer_policy_export COMMAND phasesync_train_policy_export_test
  "${CMAKE_CURRENT_BINARY_DIR}/policy_export_test")
set_tests_properties(trainer_policy_export PROPERTIES LABELS trainer TIMEOUT 120)
# The smoke run's checkpoint reloads into a fresh network that acts as its exported policy does,
# and the export pins the inputs WFC holds constant.
phasesync_train_test(phasesync_train_smoke_outputs_test tests/smoke_outputs_test.cpp)
add_test(NAME trainer_smoke_outputs COMMAND phasesync_train_smoke_outputs_test
  "${CMAKE_CURRENT_BINARY_DIR}/smoke")
set_tests_properties(trainer_smoke_outputs PROPERTIES LABELS trainer TIMEOUT 120
  FIXTURES_REQUIRED trainer_smoke_run)
# An inverted jump range is refused before anything runs (perturbation_config_error).
phasesync_add_expect_test(NAME trainer_rejects_inverted_shift_range EXIT nonzero
  MATCHES "phase_shift_min_cycles exceeds phase_shift_max_cycles" LABELS trainer
  COMMAND phasesync-train --smoke --out "${CMAKE_CURRENT_BINARY_DIR}/smoke_bad" --fresh
    --phase-shift-prob 1 --phase-shift-min 0.30 --phase-shift-max 0.10)
phasesync_add_expect_test(NAME trainer_rejects_inverted_derating_range EXIT nonzero
  MATCHES "derating scales must satisfy" LABELS trainer
  COMMAND phasesync-train --smoke --out "${CMAKE_CURRENT_BINARY_DIR}/smoke_bad" --fresh
    --derating-prob 1 --derating-min-scale 0.8 --derating-max-scale 0.4)
set_tests_properties(trainer_rejects_inverted_shift_range trainer_rejects_inverted_derating_range
  PROPERTIES TIMEOUT 60)
# --fresh deletes only the trainer's own checkpoint and log (docs/decisions.md, "What --overwrite
# may replace"): a user's folder named checkpoint/ under --out survives it byte for byte, and the
# run is refused before it trains.
add_test(NAME trainer_fresh_keeps_foreign_folder
  COMMAND ${CMAKE_COMMAND} -DMODE=foreign "-DDIR=${CMAKE_CURRENT_BINARY_DIR}/fresh_foreign"
    "-DUSER_DIR=${CMAKE_CURRENT_BINARY_DIR}/fresh_foreign/checkpoint"
    "-DEXPECT_REGEX=checkpoint holds '(data|notes\\.txt)', which no phasesync-train checkpoint has; it is left untouched"
    -P ${PROJECT_SOURCE_DIR}/sim/tests/out_folder_test.cmake --
    $<TARGET_FILE:phasesync-train> --smoke --fresh --out "${CMAKE_CURRENT_BINARY_DIR}/fresh_foreign")
set_tests_properties(trainer_fresh_keeps_foreign_folder PROPERTIES LABELS trainer TIMEOUT 60)
# Data-parallel PPO over Gloo on 127.0.0.1 (docs/scale-out.md): two ranks against one process,
# resumes across world sizes, mismatched ranks and a killed peer (tests/distributed_test.sh).
add_test(NAME trainer_distributed COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/distributed_test.sh
  $<TARGET_FILE:phasesync-train> "${CMAKE_CURRENT_BINARY_DIR}/distributed")
set_tests_properties(trainer_distributed PROPERTIES LABELS trainer TIMEOUT 180)
# --distributed without a rank 0 to reach, or with a rank outside the world: refused before
# anything is written.
phasesync_add_expect_test(NAME trainer_distributed_needs_master_addr EXIT nonzero LABELS trainer
  MATCHES "phasesync-train: MASTER_ADDR is not set"
  COMMAND ${CMAKE_COMMAND} -E env --unset=MASTER_ADDR RANK=0 WORLD_SIZE=2
    $<TARGET_FILE:phasesync-train> --distributed --out "${CMAKE_CURRENT_BINARY_DIR}/dist_bad")
phasesync_add_expect_test(NAME trainer_distributed_rank_in_world EXIT nonzero LABELS trainer
  MATCHES "phasesync-train: RANK=2 is not below WORLD_SIZE=2"
  COMMAND ${CMAKE_COMMAND} -E env MASTER_ADDR=127.0.0.1 RANK=2 WORLD_SIZE=2
    $<TARGET_FILE:phasesync-train> --distributed --out "${CMAKE_CURRENT_BINARY_DIR}/dist_bad")

# The joint-angle reconstructor trainer phasesync-train-recon (Section IV;
# docs/reconstruction.md): libtorch, the IMU recording loader of the library and the simulator's
# SVG writer for the prediction plot.
add_executable(phasesync-train-recon phasesync_train_recon.cpp recon/recording_windows.cpp
  recon/recon_evaluation.cpp)
target_link_libraries(phasesync-train-recon PRIVATE phasesync_sim torch CLI11::CLI11
  Threads::Threads phasesync_train_common phasesync_project_options)
target_compile_features(phasesync-train-recon PRIVATE cxx_std_17)

# Smoke training for CI: three tiny generated recordings, 2 epochs; the program checks that the loss
# is finite, that the exported file reloads with JointAngleReconstructor and reproduces the libtorch
# model on the test windows, and that the metrics are finite (it exits non-zero otherwise).
add_test(NAME recon_trainer_smoke
  COMMAND phasesync-train-recon --smoke --out "${CMAKE_CURRENT_BINARY_DIR}/recon_smoke")
set_tests_properties(recon_trainer_smoke PROPERTIES LABELS trainer TIMEOUT 300)
