# Per-step benchmarks (bench/README.md). Meaningful figures need a Release build:
#   cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=Release && bench/run.sh build-bench
find_package(benchmark REQUIRED)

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
