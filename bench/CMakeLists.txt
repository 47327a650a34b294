# Per-step benchmarks (bench/README.md). Meaningful figures need a Release build:
#   cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=Release && bench/run.sh build-bench
find_package(benchmark REQUIRED)
# PHASESYNC_NATIVE (top-level CMakeLists.txt) applies to every benchmark here.
link_libraries(phasesync_native_options)

add_executable(bench_step bench_step.cpp)
target_link_libraries(bench_step PRIVATE phasesync::phasesync phasesync_project_options
  benchmark::benchmark)
target_compile_definitions(bench_step PRIVATE PHASESYNC_DATA_DIR="${PHASESYNC_DATA_DIR}")

# Smoke test: CI checks that every benchmark runs, not how fast.
add_test(NAME bench_step_smoke COMMAND bench_step --benchmark_min_time=0.01)
set_tests_properties(bench_step_smoke PROPERTIES LABELS bench TIMEOUT 120)

# Joint-angle reconstructor step() (Section IV; docs/reconstruction.md), float and double.
add_executable(bench_reconstructor bench_reconstructor.cpp)
target_link_libraries(bench_reconstructor PRIVATE phasesync::phasesync phasesync_project_options
  benchmark::benchmark)
target_compile_definitions(bench_reconstructor PRIVATE
  PHASESYNC_RECONSTRUCTOR_MODEL="${PROJECT_SOURCE_DIR}/tests/data/test_reconstructor.safetensors")
add_test(NAME bench_reconstructor_smoke COMMAND bench_reconstructor --benchmark_min_time=0.01)
set_tests_properties(bench_reconstructor_smoke PROPERTIES LABELS bench TIMEOUT 120)

# The paper-size recurrent actor: the pre-issue-17 Eigen path, the tiled single step and the
# batched step, with the multiply-add floor and this core's measured peak (bench/README.md).
add_executable(bench_actor bench_actor.cpp)
target_link_libraries(bench_actor PRIVATE phasesync::phasesync phasesync_project_options
  benchmark::benchmark)
add_test(NAME bench_actor_smoke COMMAND bench_actor --benchmark_min_time=0.01
  --benchmark_repetitions=1)
set_tests_properties(bench_actor_smoke PROPERTIES LABELS bench TIMEOUT 120)

# The pre-issue-17 reference step (tests/support/pre_issue17_reference.hpp) runs beside the new one
# in bench_step, and alone in the callgrind driver bench_step_instructions (bench/README.md).
target_include_directories(bench_step PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
add_executable(bench_step_instructions bench_step_instructions.cpp)
target_link_libraries(bench_step_instructions PRIVATE phasesync::phasesync
  phasesync_project_options)
target_include_directories(bench_step_instructions PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_compile_definitions(bench_step_instructions PRIVATE
  PHASESYNC_DATA_DIR="${PHASESYNC_DATA_DIR}")
add_test(NAME bench_step_instructions_smoke COMMAND bench_step_instructions 2048)
set_tests_properties(bench_step_instructions_smoke PROPERTIES LABELS bench TIMEOUT 120)

# The simulator's benchmarks (bench/sim/, bench/README.md): raw Bullet physics steps and batched
# closed-loop rollouts. Plain programs (no Google Benchmark), built when the simulator is.
if(TARGET phasesync_sim)
  add_executable(phasesync_sim_bench_physics sim/bench_physics.cpp)
  target_link_libraries(phasesync_sim_bench_physics PRIVATE phasesync_sim phasesync_project_options)
  add_executable(phasesync_sim_bench_rollout sim/bench_rollout.cpp)
  target_link_libraries(phasesync_sim_bench_rollout PRIVATE phasesync_sim phasesync_project_options)
endif()
