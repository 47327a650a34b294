# The loader fuzz harnesses (docs/fuzzing.md): a separate project, because libFuzzer needs clang
# while the main build uses the system compiler.
#   cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++
#   cmake --build build-fuzz -j2 && ctest --test-dir build-fuzz
# Each harness first replays its regression inputs (regressions/<harness>/), then fuzzes for
# PHASESYNC_FUZZ_SECONDS from the seed corpus (the shipped files, plus writer-made seeds for the
# formats that ship none). tests/fuzz/run.sh runs them for as long as you like.
cmake_minimum_required(VERSION 3.16)
project(phasesync_fuzz LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz harnesses need clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(PHASESYNC_FUZZ_SECONDS 8 CACHE STRING "Seconds of fuzzing per harness in ctest")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
get_filename_component(PHASESYNC_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
set(sanitizers -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)

add_executable(write_seeds write_seeds.cpp)
target_include_directories(write_seeds PRIVATE "${PHASESYNC_ROOT}/include")
target_link_libraries(write_seeds PRIVATE Eigen3::Eigen)

enable_testing()
add_test(NAME fuzz_seeds COMMAND write_seeds "${CMAKE_CURRENT_BINARY_DIR}/seeds")
set_tests_properties(fuzz_seeds PROPERTIES FIXTURES_SETUP fuzz_seeds)

set(seeds_safetensors "${PHASESYNC_ROOT}/data/models/test_policy.safetensors"
  "${PHASESYNC_ROOT}/tests/data/test_reconstructor.safetensors")
set(seeds_recurrent_actor "${PHASESYNC_ROOT}/data/models/test_policy.safetensors")
set(seeds_joint_angle_reconstructor "${PHASESYNC_ROOT}/tests/data/test_reconstructor.safetensors"
  "${PHASESYNC_ROOT}/data/models/joint_angle_reconstructor.safetensors"
  "${CMAKE_CURRENT_BINARY_DIR}/seeds/joint_angle_reconstructor")
set(seeds_nominal_gait_csv "${PHASESYNC_ROOT}/data/nominal_gait_fukuchi2018.csv")
set(seeds_motion_bank_csv "${CMAKE_CURRENT_BINARY_DIR}/seeds/motion_bank_csv")
set(seeds_imu_csv "${CMAKE_CURRENT_BINARY_DIR}/seeds/imu_csv")

foreach(harness safetensors recurrent_actor joint_angle_reconstructor motion_bank_csv
    nominal_gait_csv imu_csv)
  add_executable(fuzz_${harness} fuzz_${harness}.cpp)
  target_include_directories(fuzz_${harness} PRIVATE "${PHASESYNC_ROOT}/include")
  target_link_libraries(fuzz_${harness} PRIVATE Eigen3::Eigen)
  target_compile_options(fuzz_${harness} PRIVATE -g -O1 -Wall -Wextra -Werror ${sanitizers})
  target_link_options(fuzz_${harness} PRIVATE ${sanitizers})
  add_test(NAME fuzz_${harness}
    COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/run.sh" $<TARGET_FILE:fuzz_${harness}>
      ${PHASESYNC_FUZZ_SECONDS} "${CMAKE_CURRENT_SOURCE_DIR}/regressions/${harness}"
      ${seeds_${harness}})
  set_tests_properties(fuzz_${harness} PROPERTIES FIXTURES_REQUIRED fuzz_seeds LABELS fuzz)
endforeach()
