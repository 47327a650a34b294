# Bullet reference simulator (docs/model.md): the static library phasesync_sim, its programs and
# their tests (the benchmarks are in bench/sim/). Bullet must be the double-precision build:
# CMake's FindBullet picks the single-precision libraries, so use pkg-config's bullet-float64 (it
# adds -DBT_USE_DOUBLE_PRECISION).
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
# Bullet's headers warn under -Wpedantic; mark them SYSTEM so -Werror builds stay clean.
get_target_property(PHASESYNC_BULLET_INCLUDES PkgConfig::BULLET64 INTERFACE_INCLUDE_DIRECTORIES)
set_target_properties(PkgConfig::BULLET64 PROPERTIES
  INTERFACE_SYSTEM_INCLUDE_DIRECTORIES "${PHASESYNC_BULLET_INCLUDES}")

# Follows PHASESYNC_BUILD_TESTS, so a build without tests (scripts/run.sh) compiles no test binary.
option(PHASESYNC_BUILD_SIM_TESTS "Build the simulator's Catch2 tests" ${PHASESYNC_BUILD_TESTS})

# Every source in a layer folder of sim/src/ joins the library, except the programs' main files in
# sim/src/cli/, each named after its binary (docs/architecture.md, "sim/").
file(GLOB PHASESYNC_SIM_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*/*.cpp")
list(FILTER PHASESYNC_SIM_SOURCES EXCLUDE REGEX "/src/cli/phasesync-[^/]*\\.cpp$")
# The physics engines behind ExoSim, one folder each (docs/engines.md); MuJoCo only with
# PHASESYNC_WITH_MUJOCO.
file(GLOB PHASESYNC_SIM_BULLET_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/physics/bullet/*.cpp")
list(APPEND PHASESYNC_SIM_SOURCES ${PHASESYNC_SIM_BULLET_SOURCES})
add_library(phasesync_sim STATIC ${PHASESYNC_SIM_SOURCES})
add_library(phasesync::sim ALIAS phasesync_sim)
target_include_directories(phasesync_sim PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
# The public headers do not include Bullet (ExoSim keeps its engine behind a pointer; only the
# private sim/src/physics/bullet/bullet_engine.hpp, included by bullet/ alone, does), so
# Bullet is a private dependency; CMake still links it into consumers of the static library.
# The simulator's outputs use nlohmann/json (json_output.hpp) and its studies declare their
# options with CLI11 (study.hpp); both are header-only and stay out of include/phasesync/.
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3.9 REQUIRED)
# MuJoCo is included only by the .cpp files of the layers that use it (never by a public
# phasesync_sim header); the tests of the robot files load them with it (docs/robot-files.md).
if(PHASESYNC_WITH_MUJOCO)
  find_package(mujoco REQUIRED)
endif()
target_link_libraries(phasesync_sim PUBLIC phasesync::phasesync CLI11::CLI11
  nlohmann_json::nlohmann_json phasesync_native_options PRIVATE PkgConfig::BULLET64 phasesync_project_options)
target_compile_features(phasesync_sim PUBLIC cxx_std_17)
# ExoSim's MuJoCo engine (sim/src/physics/mujoco/, docs/engines.md): MuJoCo stays private to
# those files; PHASESYNC_WITH_MUJOCO tells the engine factory (physics_engine.cpp) it is there.
if(PHASESYNC_WITH_MUJOCO)
  file(GLOB PHASESYNC_SIM_MUJOCO_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/physics/mujoco/*.cpp")
  target_sources(phasesync_sim PRIVATE ${PHASESYNC_SIM_MUJOCO_SOURCES})
  target_link_libraries(phasesync_sim PRIVATE mujoco::mujoco)
  target_compile_definitions(phasesync_sim PRIVATE PHASESYNC_WITH_MUJOCO=1)
endif()

if(PHASESYNC_BUILD_SIM_TESTS)
  find_package(Catch2 2 REQUIRED)
  find_package(Threads REQUIRED)
  enable_testing()
  file(GLOB PHASESYNC_SIM_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.cpp")
  add_executable(phasesync_sim_tests tests/main.cpp ${PHASESYNC_SIM_TEST_SOURCES})
  target_link_libraries(phasesync_sim_tests PRIVATE phasesync_sim phasesync_project_options
    Catch2::Catch2 Threads::Threads)
  target_include_directories(phasesync_sim_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  phasesync_discover_catch_tests(phasesync_sim_tests)
  if(PHASESYNC_WITH_MUJOCO)
    target_link_libraries(phasesync_sim_tests PRIVATE mujoco::mujoco)
    target_compile_definitions(phasesync_sim_tests PRIVATE PHASESYNC_WITH_MUJOCO=1)
  endif()
endif()

# The evaluation program phasesync-sim (docs/protocols.md) and CTest smoke runs of its CLI: a
# 2-trial consistency run in two shards in harness mode, their merge, and tiny runs of the other
# subcommands; each finishes in seconds.
find_package(Threads REQUIRED)
add_executable(phasesync-sim src/cli/phasesync-sim.cpp)
target_link_libraries(phasesync-sim PRIVATE phasesync_sim CLI11::CLI11 Threads::Threads
  phasesync_project_options)
target_compile_definitions(phasesync-sim PRIVATE PHASESYNC_SIM_VERSION="${phasesync_VERSION}")
# The human phase on real recordings (docs/real-data.md).
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(phasesync_sim PRIVATE nlohmann_json::nlohmann_json)
add_executable(phasesync-real-eval src/cli/phasesync-real-eval.cpp)
target_link_libraries(phasesync-real-eval PRIVATE phasesync_sim CLI11::CLI11
  phasesync_project_options)
# The synthetic IMU corpus for the gait reconstruction (docs/imu-corpus.md).
add_executable(phasesync-imu-corpus src/cli/phasesync-imu-corpus.cpp)
target_link_libraries(phasesync-imu-corpus PRIVATE phasesync_sim CLI11::CLI11
  phasesync_project_options)
# The robot as files (docs/robot-files.md): phasesync-model-export writes the URDF and the MJCF;
# CTest checks that check_urdf accepts the URDF and that the shipped copies in data/robot/ equal a
# fresh export byte for byte.
add_executable(phasesync-model-export src/cli/phasesync-model-export.cpp)
target_link_libraries(phasesync-model-export PRIVATE phasesync_sim CLI11::CLI11
  phasesync_project_options)
if(PHASESYNC_BUILD_SIM_TESTS)
  set(PHASESYNC_ROBOT_FILES_DIR "${CMAKE_CURRENT_BINARY_DIR}/robot-files")
  add_test(NAME model_export_cli COMMAND phasesync-model-export --quiet --overwrite
    --out ${PHASESYNC_ROBOT_FILES_DIR})
  set_tests_properties(model_export_cli PROPERTIES FIXTURES_SETUP model_export LABELS sim)
  find_program(PHASESYNC_CHECK_URDF check_urdf)
  if(PHASESYNC_CHECK_URDF)
    phasesync_add_expect_test(NAME model_export_check_urdf EXIT 0 LABELS sim
      FIXTURES_REQUIRED model_export
      MATCHES "robot name is: phasesync_exo.*Successfully Parsed XML.*root Link: base has 1 child"
      COMMAND ${PHASESYNC_CHECK_URDF} ${PHASESYNC_ROBOT_FILES_DIR}/phasesync_exo.urdf)
  else()
    # Debian liburdfdom-tools (./scripts/install-deps.sh --checks); skipped, and test.sh fails on it.
    add_test(NAME model_export_check_urdf COMMAND ${CMAKE_COMMAND} -E echo
      "PHASESYNC_TEST_SKIPPED: check_urdf not found (Debian liburdfdom-tools)")
    set_tests_properties(model_export_check_urdf PROPERTIES LABELS sim
      SKIP_REGULAR_EXPRESSION PHASESYNC_TEST_SKIPPED)
  endif()
  # A second export without --overwrite is refused; a file it did not write is refused even with
  # it (robot_file_output.hpp).
  phasesync_add_expect_test(NAME model_export_refuses_earlier EXIT 1 LABELS sim
    FIXTURES_REQUIRED model_export MATCHES "phasesync_exo.xml: holds an earlier export; pass --overwrite"
    COMMAND phasesync-model-export --mjcf ${PHASESYNC_ROBOT_FILES_DIR}/phasesync_exo.xml)
  file(WRITE "${PHASESYNC_ROBOT_FILES_DIR}-user/mine.xml" "<mujoco model=\"a user's own\"/>\n")
  phasesync_add_expect_test(NAME model_export_refuses_foreign EXIT 1 LABELS sim
    MATCHES "mine.xml: exists and is not a file phasesync-model-export wrote; it is never replaced, even with --overwrite"
    COMMAND phasesync-model-export --overwrite --mjcf ${PHASESYNC_ROBOT_FILES_DIR}-user/mine.xml)
  phasesync_add_expect_test(NAME model_export_same_file EXIT 2 LABELS sim
    MATCHES "--urdf and --mjcf name the same file"
    COMMAND phasesync-model-export --urdf ${PHASESYNC_ROBOT_FILES_DIR}-user/exo
      --mjcf ${PHASESYNC_ROBOT_FILES_DIR}-user/exo)
  phasesync_add_expect_test(NAME model_export_no_output EXIT 2 LABELS sim
    MATCHES "give --out DIR, or --urdf FILE and/or --mjcf FILE" COMMAND phasesync-model-export)
  foreach(file phasesync_exo.urdf phasesync_exo.xml)
    phasesync_add_expect_test(NAME model_export_shipped_${file} EXIT 0 LABELS sim
      FIXTURES_REQUIRED model_export MATCHES "equals the shipped"
      COMMAND ${CMAKE_COMMAND} -DFRESH=${PHASESYNC_ROBOT_FILES_DIR}/${file}
      -DSHIPPED=${PROJECT_SOURCE_DIR}/data/robot/${file}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/robot_files_shipped.cmake)
  endforeach()
endif()
# `cmake --install` puts the programs the README runs into <prefix>/bin; the shipped policy is in
# data/models/, installed with the data in <prefix>/share/phasesync/data, where an installed
# program looks when the source tree it was built from is gone (source_or_installed(),
# common/paper_bank.hpp).
include(GNUInstallDirs)
if(PHASESYNC_INSTALL)
  install(TARGETS phasesync-sim phasesync-real-eval phasesync-imu-corpus phasesync-model-export
    RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
endif()
file(RELATIVE_PATH PHASESYNC_SIM_SHARE_FROM_BIN "/prefix/${CMAKE_INSTALL_BINDIR}"
  "/prefix/${CMAKE_INSTALL_DATADIR}/phasesync")
set_property(SOURCE src/common/paper_bank.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  PHASESYNC_SIM_SHARE_FROM_BIN="${PHASESYNC_SIM_SHARE_FROM_BIN}")
# The source tree as an absolute path: __FILE__ is relative under ccache's CCACHE_BASEDIR, and a
# relative data path breaks a program started from another folder.
set_property(SOURCE src/common/paper_bank.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  PHASESYNC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(PHASESYNC_BUILD_SIM_TESTS)
  set(PHASESYNC_SIM_SMOKE "${CMAKE_CURRENT_BINARY_DIR}/cli-smoke")
  set(PHASESYNC_SIM_SMOKE_ARGS --harness --quiet --duration 2 --overwrite)
  foreach(k 1 2)
    add_test(NAME sim_cli_consistency_shard${k}
      COMMAND phasesync-sim consistency ${PHASESYNC_SIM_SMOKE_ARGS} --trials-limit 2
        --shard ${k}/2 --out ${PHASESYNC_SIM_SMOKE}/shard${k})
    set_tests_properties(sim_cli_consistency_shard${k} PROPERTIES FIXTURES_SETUP sim_cli_shards)
  endforeach()
  add_test(NAME sim_cli_merge COMMAND phasesync-sim merge --quiet --overwrite
    ${PHASESYNC_SIM_SMOKE}/shard1
    ${PHASESYNC_SIM_SMOKE}/shard2 --out ${PHASESYNC_SIM_SMOKE}/merged)
  set_tests_properties(sim_cli_merge PROPERTIES FIXTURES_REQUIRED sim_cli_shards
    FIXTURES_SETUP sim_cli_merged)
  add_test(NAME sim_cli_merged_summary
    COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/merged/summary.json)
  set_tests_properties(sim_cli_merged_summary PROPERTIES FIXTURES_REQUIRED sim_cli_merged
    PASS_REGULAR_EXPRESSION "\"phase_mae_deg\"")
  add_test(NAME sim_cli_reacquisition COMMAND phasesync-sim reacquisition
    ${PHASESYNC_SIM_SMOKE_ARGS} --trials-limit 3 --out ${PHASESYNC_SIM_SMOKE}/reacquisition)
  set_tests_properties(sim_cli_reacquisition PROPERTIES FIXTURES_SETUP sim_cli_reacquisition)
  add_test(NAME sim_cli_grid COMMAND phasesync-sim grid ${PHASESYNC_SIM_SMOKE_ARGS}
    --trials-limit 2 --no-csv --out ${PHASESYNC_SIM_SMOKE}/grid)
  add_test(NAME sim_cli_derating COMMAND phasesync-sim derating --harness --quiet --duration 3
    --overwrite
    --starts 1 --derate-start 2.5 --derate-end 3.5 --out ${PHASESYNC_SIM_SMOKE}/derating)
  # What the tiny runs measured, not only their exit codes: the grid's trials completed with a
  # finite hip RMSE per condition; the misaligned onset makes FC reset jump (once, backwards)
  # and HCA not; the derating run keeps walking and recovers.
  set_tests_properties(sim_cli_grid PROPERTIES FIXTURES_SETUP sim_cli_grid)
  set_tests_properties(sim_cli_reacquisition PROPERTIES FIXTURES_SETUP sim_cli_reacquisition)
  set_tests_properties(sim_cli_derating PROPERTIES FIXTURES_SETUP sim_cli_derating)
  phasesync_add_expect_test(NAME sim_cli_grid_summary EXIT 0 LABELS sim
    FIXTURES_REQUIRED sim_cli_grid
    MATCHES "\"trials\": 2,[^}]*\"completed\": 2,.*\"hip_rmse_deg\": [0-9]"
    COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/grid/summary.json)
  phasesync_add_expect_test(NAME sim_cli_reacquisition_summary EXIT 0 LABELS sim
    FIXTURES_REQUIRED sim_cli_reacquisition
    MATCHES "\"FC-reset\": [{][^}]*\"onset_jumps\": 1,\n *\"backward_jumps\": 1,.*\"HCA\": [{][^}]*\"onset_jumps\": 0,"
    COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/reacquisition/summary.json)
  phasesync_add_expect_test(NAME sim_cli_derating_summary EXIT 0 LABELS sim
    FIXTURES_REQUIRED sim_cli_derating
    MATCHES "\"derating\": [{].*\"walking_continues\": 1,\n *\"recovered\": 1,\n *\"recovery_time_s_mean\": [0-9]"
    COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/derating/summary.json)
  # The faults study's CI version (docs/faults/): an encoder NaN of one step is held and
  # reported as resumed; one of 0.1 s trips the watchdog; HCA walks on without a reference jump.
  add_test(NAME sim_cli_faults COMMAND phasesync-sim faults --quiet --no-csv --overwrite
    --faults encoder_nan --levels 2 --onsets 1 --rule HCA --before 2 --after 3
    --out ${PHASESYNC_SIM_SMOKE}/faults)
  set_tests_properties(sim_cli_faults PROPERTIES FIXTURES_SETUP sim_cli_faults LABELS sim)
  phasesync_add_expect_test(NAME sim_cli_faults_summary EXIT 0 LABELS sim
    FIXTURES_REQUIRED sim_cli_faults
    MATCHES "\"walking_continues\": 1,\n *\"trials_with_reference_jumps\": 0,.*\"result_codes\": \"ErrorNonFinite, Ok, ResumedAfterHold\".*\"result_codes\": \"ErrorWatchdogTripped, ErrorNonFinite, Ok, ResumedAfterHold\".*\"faults_envelope_hca\""
    COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/faults/summary.json)
  add_test(NAME sim_cli_rollout COMMAND phasesync-sim rollout --harness --quiet --rule RRC --overwrite
    --cadence 1.1 --warmup 1 --length 2 --out ${PHASESYNC_SIM_SMOKE}/rollout)
  set_tests_properties(sim_cli_rollout PROPERTIES FIXTURES_SETUP sim_cli_rollout)
  phasesync_add_expect_test(NAME sim_cli_bad_shard EXIT nonzero
    MATCHES "--shard: expected K/N with integers 1 <= K <= N <= 100000, got .3/2."
    COMMAND phasesync-sim consistency --shard 3/2)
  # --engine names what it accepts (docs/engines.md); the summary records the engine.
  phasesync_add_expect_test(NAME sim_cli_bad_engine EXIT nonzero
    MATCHES "--engine: expected bullet or mujoco, got .ode."
    COMMAND phasesync-sim grid --engine ode)
  # The contact a sweep varies (docs/engines.md, "Contact parameters"): each value refused by
  # name, MuJoCo's only with --engine mujoco, and recorded in the summary when set.
  phasesync_add_expect_test(NAME sim_cli_bad_mujoco_solref EXIT nonzero
    MATCHES "--mujoco-solref: item 1: expected a number in \\[0.008333[0-9]*, 1\\], got .0.001."
    COMMAND phasesync-sim consistency --engine mujoco --mujoco-solref 0.001,1)
  phasesync_add_expect_test(NAME sim_cli_bad_mujoco_solimp EXIT nonzero
    MATCHES "--mujoco-solimp: expected 3 comma-separated numbers, got .0.9,0.95."
    COMMAND phasesync-sim consistency --engine mujoco --mujoco-solimp 0.9,0.95)
  phasesync_add_expect_test(NAME sim_cli_solref_needs_mujoco EXIT nonzero
    MATCHES "MuJoCo's contact; add --engine mujoco"
    COMMAND phasesync-sim consistency --mujoco-solref 0.01,1 --trials-limit 1)
  phasesync_add_expect_test(NAME sim_cli_bad_ground_friction EXIT nonzero
    MATCHES "--ground-friction: expected a number in \\[0.05, 3\\], got .nan."
    COMMAND phasesync-sim grid --ground-friction nan)
  phasesync_add_expect_test(NAME sim_cli_grid_engine EXIT 0 LABELS sim
    FIXTURES_REQUIRED sim_cli_grid MATCHES "\"engine\": \"bullet\""
    COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/grid/summary.json)
  # A short free-mode MuJoCo run of each study with the shipped policy (docs/engines.md).
  if(PHASESYNC_WITH_MUJOCO)
    set(PHASESYNC_SIM_MUJOCO_STUDIES grid consistency reacquisition derating faults rollout)
    foreach(study ${PHASESYNC_SIM_MUJOCO_STUDIES})
      set(extra --trials-limit 2 --duration 2)
      if(study STREQUAL "derating")
        set(extra --starts 1 --duration 3 --derate-start 2.5 --derate-end 3.5)
      elseif(study STREQUAL "faults")
        set(extra --faults encoder_nan --levels 2 --onsets 1 --rule HCA --before 2 --after 3)
      elseif(study STREQUAL "rollout")
        set(extra --rule HCA --warmup 1 --length 2)
      endif()
      add_test(NAME sim_cli_mujoco_${study} COMMAND phasesync-sim ${study} --engine mujoco --quiet
        --no-csv --overwrite ${extra} --out ${PHASESYNC_SIM_SMOKE}/mujoco/${study})
      set_tests_properties(sim_cli_mujoco_${study} PROPERTIES LABELS sim
        FIXTURES_SETUP sim_cli_mujoco_${study})
      phasesync_add_expect_test(NAME sim_cli_mujoco_${study}_summary EXIT 0 LABELS sim
        FIXTURES_REQUIRED sim_cli_mujoco_${study} MATCHES "\"engine\": \"mujoco\""
        COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/mujoco/${study}/summary.json)
    endforeach()
    # The contact sweep's tool (tools/mujoco_contact_sweep.py) end to end, cut to seconds.
    find_package(Python3 COMPONENTS Interpreter)
    if(Python3_Interpreter_FOUND)
      add_test(NAME mujoco_contact_sweep_clean COMMAND ${CMAKE_COMMAND} -E rm -rf
        ${PHASESYNC_SIM_SMOKE}/mujoco/sweep ${PHASESYNC_SIM_SMOKE}/mujoco/sweep.incomplete)
      set_tests_properties(mujoco_contact_sweep_clean PROPERTIES LABELS sim
        FIXTURES_SETUP mujoco_contact_sweep)
      phasesync_add_expect_test(NAME mujoco_contact_sweep EXIT 0 LABELS sim
        FIXTURES_REQUIRED mujoco_contact_sweep
        MATCHES "\\| nominal \\| 2/2 \\| [0-9.]+ \\| 0/3 \\|.*\\| friction 0.6 \\| 2/2 \\|"
        COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/mujoco_contact_sweep.py
        --sim $<TARGET_FILE:phasesync-sim> --quick --out ${PHASESYNC_SIM_SMOKE}/mujoco/sweep)
    endif()
    add_test(NAME sim_cli_mujoco_contact COMMAND phasesync-sim consistency --engine mujoco --quiet
      --no-csv --overwrite --trials-limit 1 --duration 2 --ground-friction 0.8
      --mujoco-solref 0.01,1 --mujoco-solimp 0.8,0.95,0.002
      --out ${PHASESYNC_SIM_SMOKE}/mujoco/contact)
    set_tests_properties(sim_cli_mujoco_contact PROPERTIES LABELS sim
      FIXTURES_SETUP sim_cli_mujoco_contact)
    phasesync_add_expect_test(NAME sim_cli_mujoco_contact_summary EXIT 0 LABELS sim
      FIXTURES_REQUIRED sim_cli_mujoco_contact
      MATCHES "\"ground_friction\": \"0.8\",\n *\"mujoco_solref\": \"0.01,1\",\n *\"mujoco_solimp\": \"0.8,0.95,0.002\""
      COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/mujoco/contact/summary.json)
  endif()
  # The consistency study while the walk changes (docs/changing-gait.md): the cadence targets and
  # the kinematic human's ramp, recorded in the summary; the ramp needs the sensed human.
  add_test(NAME sim_cli_consistency_cadence_ramp COMMAND phasesync-sim consistency --sensed-human
    --quiet --no-csv --overwrite --cadence-to 0.7 --cadence-ramp-s 5 --trials-limit 3
    --duration 2 --out ${PHASESYNC_SIM_SMOKE}/cadence_ramp)
  set_tests_properties(sim_cli_consistency_cadence_ramp PROPERTIES LABELS sim
    FIXTURES_SETUP sim_cli_cadence_ramp)
  phasesync_add_expect_test(NAME sim_cli_consistency_cadence_ramp_summary EXIT 0 LABELS sim
    FIXTURES_REQUIRED sim_cli_cadence_ramp
    MATCHES "\"cadence_to\": \"0.7\",\n *\"cadence_ramp_s\": \"5\""
    COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/cadence_ramp/summary.json)
  # The ramp reaches the human: a near-instant change (0.05 s) scores differently from 5 s.
  find_package(Python3 COMPONENTS Interpreter)
  add_test(NAME sim_cli_consistency_cadence_step COMMAND phasesync-sim consistency --sensed-human
    --quiet --no-csv --overwrite --cadence-to 0.7 --cadence-ramp-s 0.05 --trials-limit 3
    --duration 2 --out ${PHASESYNC_SIM_SMOKE}/cadence_step)
  set_tests_properties(sim_cli_consistency_cadence_step PROPERTIES LABELS sim
    FIXTURES_SETUP sim_cli_cadence_step)
  if(Python3_Interpreter_FOUND)
    phasesync_add_expect_test(NAME sim_cli_cadence_ramp_acts EXIT 1 LABELS sim
      FIXTURES_REQUIRED sim_cli_cadence_ramp sim_cli_cadence_step
      MATCHES "DIFFERENT +summary.json\n.*/rules/HCA/phase_mae_deg: "
      COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/compare_summaries.py --no-csv
      --ignore-key cadence_ramp_s ${PHASESYNC_SIM_SMOKE}/cadence_ramp
      ${PHASESYNC_SIM_SMOKE}/cadence_step)
  endif()
  phasesync_add_expect_test(NAME sim_cli_cadence_ramp_needs_sensed EXIT nonzero
    MATCHES "--cadence-ramp-s: the ramp is the kinematic human's; add --sensed-human"
    COMMAND phasesync-sim consistency --cadence-ramp-s 5 --trials-limit 1)
  phasesync_add_expect_test(NAME sim_cli_bad_cadence_to EXIT nonzero
    MATCHES "--cadence-to: expected a number in \\[0.4, 2\\], got .nan."
    COMMAND phasesync-sim consistency --cadence-to 0.6,nan)
  # Complete or absent: SIGINT and SIGKILL at several points of a run (output_directory.hpp).
  add_test(NAME sim_cli_interrupt COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/interrupt_test.sh
    $<TARGET_FILE:phasesync-sim> ${PHASESYNC_SIM_SMOKE}/interrupt)
  add_test(NAME sim_cli_merge_refusals
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/merge_refusals_test.sh
    $<TARGET_FILE:phasesync-sim> ${PHASESYNC_SIM_SMOKE}/merge_refusals)
  set_tests_properties(sim_cli_interrupt sim_cli_merge_refusals PROPERTIES LABELS sim)
  # The Slurm job-array scripts on a single-node Slurm the test starts and stops itself
  # (scripts/slurm/, docs/scale-out.md); exit 77 without slurm-wlm and munge. Label cluster:
  # scripts/test.sh runs it in build-release only. At most 2 minutes (about 20 s here).
  add_test(NAME sim_slurm_job_array COMMAND ${PROJECT_SOURCE_DIR}/tests/cluster/slurm_test.sh
    $<TARGET_FILE:phasesync-sim> ${PROJECT_SOURCE_DIR}/scripts/slurm ${PHASESYNC_SIM_SMOKE}/slurm)
  set_tests_properties(sim_slurm_job_array PROPERTIES LABELS cluster SKIP_RETURN_CODE 77
    TIMEOUT 120)
  # The human-side chain alone on the shipped reconstructor (docs/human-phase.md).
  add_test(NAME sim_cli_human COMMAND phasesync-sim human --repeats 1 --quiet --overwrite
    --out ${PHASESYNC_SIM_SMOKE}/human)
  add_test(NAME sim_cli_human_summary
    COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/human/summary.json)
  set_tests_properties(sim_cli_human PROPERTIES FIXTURES_SETUP sim_cli_human)
  set_tests_properties(sim_cli_human_summary PROPERTIES FIXTURES_REQUIRED sim_cli_human
    PASS_REGULAR_EXPRESSION "\"steady_phase_rmse_pct\"")
  # A changing-gait scenario through the whole chain (docs/changing-gait.md): a 0.6 -> 1.4 ramp
  # over 5 s with an amplitude change; and an unknown --set field refused before any output.
  add_test(NAME sim_cli_human_ramp COMMAND phasesync-sim human --repeats 1 --quiet --overwrite
    --cadences 0.6,1.4 --variants 0,8 --segment-s 12 --cadence-ramp-s 5 --standstill-s 2
    --set change_gain_boost=1.5 --out ${PHASESYNC_SIM_SMOKE}/human_ramp)
  add_test(NAME sim_cli_human_ramp_summary
    COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/human_ramp/summary.json)
  set_tests_properties(sim_cli_human_ramp PROPERTIES FIXTURES_SETUP sim_cli_human_ramp LABELS sim)
  set_tests_properties(sim_cli_human_ramp_summary PROPERTIES FIXTURES_REQUIRED sim_cli_human_ramp
    LABELS sim PASS_REGULAR_EXPRESSION "\"variants\": \\[[^]]*8[^]]*\\],[^}]*\"cadence_ramp_s\": 5\\.0.*\"name\": \"to 1\\.4x\"")
  phasesync_add_expect_test(NAME sim_cli_human_bad_set EXIT 1 LABELS sim
    MATCHES "--set no_such_field=1: unknown field 'no_such_field' \\(expected one of"
    COMMAND phasesync-sim human --quiet --set no_such_field=1
      --out ${PHASESYNC_SIM_SMOKE}/human_bad_set)
  # The real-data evaluation (docs/real-data.md): a short run on two committed TUM walks with the
  # chain, and the bad-input cases of the gait-signal CSV (each must name file, line and field).
  add_test(NAME real_eval_cli COMMAND phasesync-real-eval --quiet --overwrite
    ${PROJECT_SOURCE_DIR}/data/real/walk_5_left.csv ${PROJECT_SOURCE_DIR}/data/real/walk_6_right.csv
    --out ${PHASESYNC_SIM_SMOKE}/real)
  set_tests_properties(real_eval_cli PROPERTIES FIXTURES_SETUP sim_cli_real)
  add_test(NAME real_eval_cli_table COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/real/table.md)
  set_tests_properties(real_eval_cli_table PROPERTIES FIXTURES_REQUIRED sim_cli_real
    PASS_REGULAR_EXPRESSION "\\*\\*pooled\\*\\* \\| 18 ch -> reconstructor \\| \\*\\*[0-9.]+\\*\\*")
  # Complete or absent (output_directory.hpp): the finished run carries its COMPLETE mark, and a
  # second run into it without --overwrite is refused.
  add_test(NAME real_eval_cli_complete
    COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/real/COMPLETE)
  phasesync_add_expect_test(NAME real_eval_cli_refuses_earlier_run EXIT nonzero
    MATCHES "--out [^\n]*real[^\n]*--overwrite" LABELS sim FIXTURES_REQUIRED sim_cli_real
    COMMAND phasesync-real-eval --quiet --no-chain
    ${PROJECT_SOURCE_DIR}/data/real/walk_5_left.csv --out ${PHASESYNC_SIM_SMOKE}/real)
  set_tests_properties(real_eval_cli_complete PROPERTIES FIXTURES_REQUIRED sim_cli_real LABELS sim
    PASS_REGULAR_EXPRESSION "phasesync-real-eval")
  set(PHASESYNC_GAIT_BAD ${PROJECT_SOURCE_DIR}/tests/data/gait_signal)
  foreach(case_regex
      "missing_column|missing_column.csv:1: field 'hip_rad': missing header column"
      "text_in_number|text_in_number.csv:3: field 'hip_rad': not a number: '0.1x'"
      "time_backward|time_backward.csv:4: field 'time_s': not strictly increasing"
      "empty|empty.csv:1: field 'time_s': empty file"
      # The calibration walk's heel-contact column (docs/changing-gait.md): 0/1 only, and its
      # contacts in time order (they are row flags, so that is the rows' time order).
      "heel_contact_value|heel_contact_value.csv:5: field 'heel_contact': not 0 or 1: '0.5'"
      "heel_contact_time_order|heel_contact_time_order.csv:5: field 'time_s': not strictly increasing")
    string(REPLACE "|" ";" parts "${case_regex}")
    list(GET parts 0 case)
    list(GET parts 1 regex)
    phasesync_add_expect_test(NAME real_eval_bad_${case} EXIT nonzero MATCHES "${regex}"
      LABELS sim COMMAND phasesync-real-eval --quiet
      ${PHASESYNC_GAIT_BAD}/${case}.csv --out ${PHASESYNC_SIM_SMOKE}/real_bad_${case})
  endforeach()
  # Bad input named with what is allowed (exit code and message together).
  phasesync_add_expect_test(NAME real_eval_bad_semicolon EXIT 1 LABELS sim
    MATCHES "semicolon.csv:2: field 'time_s': missing header column: the first column must be time_s; the separator is ',' but this header uses ';'"
    COMMAND phasesync-real-eval --quiet ${PHASESYNC_GAIT_BAD}/semicolon.csv
      --out ${PHASESYNC_SIM_SMOKE}/real_bad_semicolon)
  phasesync_add_expect_test(NAME real_eval_bad_missing_file EXIT 1 LABELS sim
    MATCHES "no_such_walk.csv: field 'file': cannot open file: No such file or directory"
    COMMAND phasesync-real-eval --quiet ${PHASESYNC_GAIT_BAD}/no_such_walk.csv
      --out ${PHASESYNC_SIM_SMOKE}/real_bad_missing)
  phasesync_add_expect_test(NAME real_eval_bad_set_field EXIT 2 LABELS sim
    MATCHES "--set no_such_field=1: unknown field 'no_such_field' \\(expected one of portrait_fallback, min_cycles, [a-z_, ]*coupling_gain"
    COMMAND phasesync-real-eval --quiet --set no_such_field=1 ${PHASESYNC_GAIT_BAD}/minimal.csv
      --out ${PHASESYNC_SIM_SMOKE}/real_bad_set)
  phasesync_add_expect_test(NAME sim_cli_bad_subcommand EXIT 1 LABELS sim
    MATCHES "unknown subcommand 'consistncy' \\(expected one of grid, consistency, [a-z, ]*merge\\)"
    COMMAND phasesync-sim consistncy --out ${PHASESYNC_SIM_SMOKE}/bad_subcommand)
  phasesync_add_expect_test(NAME sim_cli_bad_policy_name EXIT 1 LABELS sim
    MATCHES "--policy: unknown policy 'feedthrough' \\(expected auto, wfc, feed-through or an actor .safetensors file\\)"
    COMMAND phasesync-sim rollout --harness --quiet --policy feedthrough
      --out ${PHASESYNC_SIM_SMOKE}/bad_policy)
  phasesync_add_expect_test(NAME sim_cli_rollout_one_rule EXIT nonzero LABELS sim
    MATCHES "--rule: expected one of FC, FC-reset, RRC, HCA, got 'FC,HCA'"
    COMMAND phasesync-sim rollout --harness --quiet --rule FC,HCA
      --out ${PHASESYNC_SIM_SMOKE}/bad_rollout_rules)
  phasesync_add_expect_test(NAME sim_cli_rollout_no_trials_limit EXIT nonzero LABELS sim
    MATCHES "--trials-limit"
    COMMAND phasesync-sim rollout --harness --quiet --trials-limit 2
      --out ${PHASESYNC_SIM_SMOKE}/bad_rollout_limit)
  # Shards of two studies: the message says the inputs mix studies (sim_cli_consistency_shard1
  # holds 1 of 2 consistency trials; sim_cli_reacquisition is a whole reacquisition run).
  phasesync_add_expect_test(NAME sim_cli_merge_two_studies EXIT 1 LABELS sim
    FIXTURES_REQUIRED sim_cli_shards sim_cli_reacquisition
    MATCHES "merge: the shards hold 1 of 2 trials of consistency; the inputs come from 2 studies \\(consistency: [^;]*shard1; reacquisition: [^)]*reacquisition\\)"
    COMMAND phasesync-sim merge --quiet ${PHASESYNC_SIM_SMOKE}/shard1
      ${PHASESYNC_SIM_SMOKE}/reacquisition --out ${PHASESYNC_SIM_SMOKE}/merged_two_studies)
  # rollout --duration overrides --length, and summary.json records the length that ran.
  add_test(NAME sim_cli_rollout_duration COMMAND phasesync-sim rollout --harness --quiet
    --overwrite --no-csv --duration 2 --out ${PHASESYNC_SIM_SMOKE}/rollout_duration)
  set_tests_properties(sim_cli_rollout_duration PROPERTIES FIXTURES_SETUP sim_cli_rollout_duration
    LABELS sim)
  add_test(NAME sim_cli_rollout_duration_recorded
    COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/rollout_duration/summary.json)
  set_tests_properties(sim_cli_rollout_duration_recorded PROPERTIES LABELS sim
    FIXTURES_REQUIRED sim_cli_rollout_duration
    PASS_REGULAR_EXPRESSION "\"rollout_duration_s\": \"2\"")
  add_test(NAME real_eval_minimal_csv COMMAND phasesync-real-eval --quiet --overwrite --skip-s 0
    ${PHASESYNC_GAIT_BAD}/minimal.csv --out ${PHASESYNC_SIM_SMOKE}/real_minimal)
  set_tests_properties(real_eval_cli real_eval_cli_table real_eval_minimal_csv PROPERTIES LABELS sim)
  # The timing study on a real human clock (docs/real-data.md): a short free-mode
  # consistency run with walk_5_left replayed through the chain, and a bad --real-human path.
  add_test(NAME sim_cli_real_human COMMAND phasesync-sim consistency --quiet --duration 2
    --overwrite --trials-limit 3 --no-csv --real-human ${PROJECT_SOURCE_DIR}/data/real/walk_5_left.csv
    --out ${PHASESYNC_SIM_SMOKE}/real_human)
  set_tests_properties(sim_cli_real_human PROPERTIES FIXTURES_SETUP sim_cli_real_human LABELS sim)
  add_test(NAME sim_cli_real_human_summary
    COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/real_human/summary.json)
  set_tests_properties(sim_cli_real_human_summary PROPERTIES FIXTURES_REQUIRED sim_cli_real_human
    LABELS sim
    PASS_REGULAR_EXPRESSION "\"human_estimate_mae_deg\"")
  add_test(NAME sim_cli_real_human_config
    COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/real_human/summary.json)
  set_tests_properties(sim_cli_real_human_config PROPERTIES FIXTURES_REQUIRED sim_cli_real_human
    LABELS sim PASS_REGULAR_EXPRESSION "real_human[^\n]*walk_5_left\\.csv")
  phasesync_add_expect_test(NAME sim_cli_real_human_bad_path EXIT nonzero
    MATCHES "--real-human: [^\n]*no_such_walk\\.csv: field 'file': cannot open" LABELS sim
    COMMAND phasesync-sim consistency --quiet
    --real-human ${PHASESYNC_SIM_SMOKE}/no_such_walk.csv --out ${PHASESYNC_SIM_SMOKE}/real_human_bad)
  phasesync_add_expect_test(NAME imu_corpus_cli EXIT 0
    MATCHES "test: [0-9]+ samples, [0-9]+ windows" LABELS sim
    COMMAND phasesync-imu-corpus --overwrite
    --out ${PHASESYNC_SIM_SMOKE}/imu_corpus --recordings 2 --duration-s 5 --seed 3 --split)
  # What --overwrite may replace (output_directory.hpp): per tool, a folder with a user's files
  # and no COMPLETE mark survives --overwrite byte for byte and the tool exits non-zero naming
  # its contents; a foreign folder under the staging name is refused too; an earlier run (COMPLETE)
  # is still replaced as a whole. The refusals come before any work, so each takes a moment.
  set(PHASESYNC_OUT_FOLDER_TEST ${CMAKE_CURRENT_SOURCE_DIR}/tests/out_folder_test.cmake)
  set(PHASESYNC_SIM_TINY consistency --harness --quiet --duration 2 --trials-limit 1 --overwrite)
  foreach(case
      "sim_cli_out_foreign|foreign|$<TARGET_FILE:phasesync-sim>;${PHASESYNC_SIM_TINY}"
      "sim_cli_out_foreign_staging|foreign_staging|$<TARGET_FILE:phasesync-sim>;${PHASESYNC_SIM_TINY}"
      "sim_cli_out_replace|replace|$<TARGET_FILE:phasesync-sim>;${PHASESYNC_SIM_TINY}"
      "sim_cli_human_out_foreign|foreign|$<TARGET_FILE:phasesync-sim>;human;--repeats;1;--quiet;--overwrite"
      "sim_cli_merge_out_foreign|foreign|$<TARGET_FILE:phasesync-sim>;merge;--quiet;--overwrite;${PHASESYNC_SIM_SMOKE}/shard1;${PHASESYNC_SIM_SMOKE}/shard2"
      "real_eval_out_foreign|foreign|$<TARGET_FILE:phasesync-real-eval>;--quiet;--overwrite;${PROJECT_SOURCE_DIR}/data/real/walk_5_left.csv"
      "imu_corpus_out_foreign|foreign|$<TARGET_FILE:phasesync-imu-corpus>;--overwrite;--recordings;2;--duration-s;5;--seed;3"
      "imu_corpus_out_replace|replace|$<TARGET_FILE:phasesync-imu-corpus>;--overwrite;--recordings;2;--duration-s;5;--seed;3")
    string(REPLACE "|" ";" parts "${case}")
    list(GET parts 0 name)
    list(GET parts 1 mode)
    list(SUBLIST parts 2 -1 command)
    set(dir ${PHASESYNC_SIM_SMOKE}/${name})
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DMODE=${mode} -DDIR=${dir}
      -P ${PHASESYNC_OUT_FOLDER_TEST} -- ${command} --out ${dir})
    set_tests_properties(${name} PROPERTIES LABELS sim)
  endforeach()
  set_tests_properties(sim_cli_merge_out_foreign PROPERTIES FIXTURES_REQUIRED sim_cli_shards)
  # Free mode without --policy drives the shipped walking policy (data/models/wfc_policy.md).
  add_test(NAME sim_cli_free_default_policy COMMAND phasesync-sim paper --quiet --duration 2
    --overwrite
    --trials-limit 2 --no-csv --out ${PHASESYNC_SIM_SMOKE}/free)
  add_test(NAME sim_cli_free_default_policy_summary
    COMMAND ${CMAKE_COMMAND} -E cat ${PHASESYNC_SIM_SMOKE}/free/consistency/summary.json)
  set_tests_properties(sim_cli_free_default_policy PROPERTIES FIXTURES_SETUP sim_cli_free)
  set_tests_properties(sim_cli_free_default_policy_summary PROPERTIES
    FIXTURES_REQUIRED sim_cli_free
    PASS_REGULAR_EXPRESSION "\"policy\": \"[^\"]*data/models/wfc_policy.safetensors\"")
  set_tests_properties(sim_cli_free_default_policy sim_cli_free_default_policy_summary
    PROPERTIES LABELS sim)
  # The acceptance checker (tools/check_acceptance.py) on that output: 2 of 357 grid trials and no derating run
  # must be reported as failed and missing (it exits 1, so only the output decides).
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    phasesync_add_expect_test(NAME check_acceptance_cli EXIT 1
      MATCHES "FAIL +grid +>= 350/357 trials complete: [0-9]+/2\n.*MISSING +derating"
      FIXTURES_REQUIRED sim_cli_free LABELS sim COMMAND ${Python3_EXECUTABLE}
      ${PROJECT_SOURCE_DIR}/tools/check_acceptance.py ${PHASESYNC_SIM_SMOKE}/free)
    # The README's shell blocks, in order, as run after its two commands (tests/readme_commands.py
    # says which blocks are skipped and how they are marked); this tree stands for ./build.
    phasesync_add_expect_test(NAME readme_commands EXIT 0 LABELS readme
      MATCHES "README shell blocks: [1-9][0-9]* run"
      COMMAND ${Python3_EXECUTABLE}
      ${PROJECT_SOURCE_DIR}/tests/readme_commands.py --source ${PROJECT_SOURCE_DIR}
      --build ${PROJECT_BINARY_DIR})
    set_tests_properties(readme_commands PROPERTIES TIMEOUT 300)
    # --help of every program: a description, a typed placeholder and a default inside its range
    # for each option (tools/check_help.py).
    add_test(NAME sim_help_text COMMAND ${Python3_EXECUTABLE}
      ${PROJECT_SOURCE_DIR}/tools/check_help.py $<TARGET_FILE:phasesync-sim> consistency
      reacquisition grid derating rollout human paper merge)
    add_test(NAME real_eval_help_text COMMAND ${Python3_EXECUTABLE}
      ${PROJECT_SOURCE_DIR}/tools/check_help.py $<TARGET_FILE:phasesync-real-eval>)
    add_test(NAME imu_corpus_help_text COMMAND ${Python3_EXECUTABLE}
      ${PROJECT_SOURCE_DIR}/tools/check_help.py $<TARGET_FILE:phasesync-imu-corpus>)
    add_test(NAME model_export_help_text COMMAND ${Python3_EXECUTABLE}
      ${PROJECT_SOURCE_DIR}/tools/check_help.py $<TARGET_FILE:phasesync-model-export>)
    set_tests_properties(sim_help_text real_eval_help_text imu_corpus_help_text
      model_export_help_text PROPERTIES LABELS sim)
    # Per-joint tracking of one rollout (tools/joint_tracking.py; docs/results.md).
    phasesync_add_expect_test(NAME joint_tracking_cli EXIT 0
      MATCHES "\\| left hip \\| [0-9.]+ \\| [+-][0-9]+ \\|.*mean filtered robot-minus-delivered error: [+-][0-9.]+ cycle"
      FIXTURES_REQUIRED sim_cli_rollout LABELS sim COMMAND ${Python3_EXECUTABLE}
      ${PROJECT_SOURCE_DIR}/tools/joint_tracking.py ${PHASESYNC_SIM_SMOKE}/rollout/rollouts/rollout_RRC.csv
      --from-s 1 --json ${PHASESYNC_SIM_SMOKE}/rollout/joint_tracking.json)
    # The converter of the real TUM walks (tools/tum_walks.py, docs/real-data.md): its unit tests,
    # the committed data/real/ format, and, where ../shared holds the source, a byte-identical
    # re-conversion of walk_4 (skipped with a message otherwise; 77 = numpy/scipy missing).
    set(PHASESYNC_TUM_WALKS_DIR "${PROJECT_SOURCE_DIR}/../shared/data/real/tum-aries-walks/data"
      CACHE PATH "The TUM walks' source folder (walk_*/), for the converter's re-conversion check")
    add_test(NAME tum_walks_converter COMMAND ${Python3_EXECUTABLE}
      ${PROJECT_SOURCE_DIR}/tools/test_tum_walks.py
      ${PHASESYNC_TUM_WALKS_DIR})
    set_tests_properties(tum_walks_converter PROPERTIES LABELS sim SKIP_RETURN_CODE 77)
    # The changing-gait error breakdown (tools/phase_error_breakdown.py, docs/changing-gait.md)
    # on series with a known split.
    add_test(NAME phase_error_breakdown COMMAND ${Python3_EXECUTABLE}
      ${PROJECT_SOURCE_DIR}/tools/test_phase_error_breakdown.py)
    set_tests_properties(phase_error_breakdown PROPERTIES LABELS sim)
    # The TUM oscillator beside phasesync on one walk: both pooled RMSEs must be below 3 % of a
    # cycle (measured: 1.13 % for the oscillator; a random phase gives 29 %). Without the
    # oscillator's source (../shared) or numpy it exits 77: skipped, never passed.
    phasesync_add_expect_test(NAME tum_oscillator_baseline EXIT 0 SKIP_RETURN_CODE 77
      MATCHES "\\| walk_6_right \\| [0-9.]+ \\| [0-9.]+ \\|"
      LABELS sim FIXTURES_REQUIRED sim_cli_real COMMAND ${Python3_EXECUTABLE}
      ${PROJECT_SOURCE_DIR}/tools/tum_oscillator_baseline.py
      ${PROJECT_SOURCE_DIR}/data/real/walk_6_right.csv --summary ${PHASESYNC_SIM_SMOKE}/real/summary.json
      --max-rmse-pct 3)
    # Three shards, merged, equal the unsharded run in every number (tools/compare_summaries.py).
    add_test(NAME sim_cli_merge_equals_unsharded
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/merge_equals_unsharded_test.sh
      $<TARGET_FILE:phasesync-sim> ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/compare_summaries.py
      ${PHASESYNC_SIM_SMOKE}/merge_equals_unsharded)
    set_tests_properties(sim_cli_merge_equals_unsharded PROPERTIES LABELS sim)
    # A file that is not a rollout time series is refused with its name and the reason.
    phasesync_add_expect_test(NAME joint_tracking_rejects_other_csv EXIT nonzero
      MATCHES "trials.csv: not a phasesync-sim rollout CSV"
      FIXTURES_REQUIRED sim_cli_rollout LABELS sim COMMAND ${Python3_EXECUTABLE}
      ${PROJECT_SOURCE_DIR}/tools/joint_tracking.py ${PHASESYNC_SIM_SMOKE}/rollout/trials.csv)
  endif()
  set_tests_properties(sim_cli_consistency_shard1 sim_cli_consistency_shard2 sim_cli_merge
    sim_cli_merged_summary sim_cli_reacquisition sim_cli_grid sim_cli_derating sim_cli_rollout
    sim_cli_bad_shard sim_cli_human sim_cli_human_summary PROPERTIES LABELS sim)
endif()
