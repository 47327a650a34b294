# CTest jobs that build tests/consumer three ways (after nlohmann/json's cmake_import tests), so
# the package's integration promises are checked rather than assumed:
#   installed     - a fresh configure + install of this source tree into a prefix under the build
#                   dir (removed first), then find_package(phasesync CONFIG REQUIRED), a check
#                   that PHASESYNC_INCLUDE_DIR and PHASESYNC_DATA_DIR point into that prefix, and
#                   the README's C++ quick start (its main.cpp blocks, extracted) on the installed data;
#   subdirectory  - add_subdirectory() of this source tree, which must add no tests/examples;
#   no_exceptions - subdirectory again, with -fno-exceptions -fno-rtti;
#   pkgconfig     - the compiler alone, with the flags `pkg-config --cflags phasesync` gives.
# Each consumer build runs its own program as its test.
set(_consumer_src "${CMAKE_CURRENT_SOURCE_DIR}/consumer")
set(_consumer_bin "${CMAKE_CURRENT_BINARY_DIR}/consumer")
set(_consumer_prefix "${_consumer_bin}/prefix")
set(_consumer_common_options -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} -DEigen3_DIR=${Eigen3_DIR})

# Fixture: phasesync installed into ${_consumer_prefix}. A separate, library-only configure keeps
# it independent of this build's options (PHASESYNC_INSTALL may be OFF here).
add_test(NAME phasesync_consumer_install_clean
         COMMAND ${CMAKE_COMMAND} -E rm -rf "${_consumer_bin}/package" "${_consumer_prefix}")
add_test(NAME phasesync_consumer_install_configure
         COMMAND ${CMAKE_COMMAND} -S "${phasesync_SOURCE_DIR}" -B "${_consumer_bin}/package"
                 -G "${CMAKE_GENERATOR}" ${_consumer_common_options} -DPHASESYNC_INSTALL=ON
                 -DPHASESYNC_BUILD_TESTS=OFF -DPHASESYNC_BUILD_EXAMPLES=OFF
                 -DPHASESYNC_BUILD_BENCHMARKS=OFF -DPHASESYNC_BUILD_SIM=OFF)
add_test(NAME phasesync_consumer_install
         COMMAND ${CMAKE_COMMAND} --install "${_consumer_bin}/package" --prefix "${_consumer_prefix}")
set_tests_properties(phasesync_consumer_install_clean phasesync_consumer_install_configure
                     phasesync_consumer_install PROPERTIES LABELS consumer)
set_tests_properties(phasesync_consumer_install_clean PROPERTIES
                     FIXTURES_SETUP phasesync_consumer_clean)
set_tests_properties(phasesync_consumer_install_configure PROPERTIES
                     FIXTURES_REQUIRED phasesync_consumer_clean
                     FIXTURES_SETUP phasesync_consumer_configured)
set_tests_properties(phasesync_consumer_install PROPERTIES
                     FIXTURES_REQUIRED "phasesync_consumer_clean;phasesync_consumer_configured"
                     FIXTURES_SETUP phasesync_consumer_prefix)

set(_consumer_installed_fixtures
    phasesync_consumer_clean phasesync_consumer_configured phasesync_consumer_prefix)

# One consumer build: configure, build and run tests/consumer in its own binary dir.
function(phasesync_add_consumer_test name)
  add_test(NAME phasesync_consumer_${name}
           COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test "${_consumer_src}" "${_consumer_bin}/${name}"
                   --build-generator "${CMAKE_GENERATOR}"
                   --build-options ${_consumer_common_options} ${ARGN}
                   --test-command ${CMAKE_CTEST_COMMAND} --output-on-failure)
  set_tests_properties(phasesync_consumer_${name} PROPERTIES TIMEOUT 300 LABELS consumer)
endfunction()

phasesync_add_consumer_test(installed -DPHASESYNC_CONSUMER_MODE=installed
                            -DCMAKE_PREFIX_PATH=${_consumer_prefix}
                            -DPHASESYNC_CONSUMER_EXPECT_PREFIX=${_consumer_prefix})
set_tests_properties(phasesync_consumer_installed PROPERTIES
                     FIXTURES_REQUIRED "${_consumer_installed_fixtures}")
phasesync_add_consumer_test(subdirectory -DPHASESYNC_CONSUMER_MODE=subdirectory
                            -DPHASESYNC_SOURCE_DIR=${phasesync_SOURCE_DIR})
phasesync_add_consumer_test(no_exceptions -DPHASESYNC_CONSUMER_MODE=subdirectory
                            -DPHASESYNC_SOURCE_DIR=${phasesync_SOURCE_DIR}
                            -DPHASESYNC_CONSUMER_NO_EXCEPTIONS=ON)

find_program(PHASESYNC_PKG_CONFIG_EXECUTABLE NAMES pkg-config pkgconf)
if(PHASESYNC_PKG_CONFIG_EXECUTABLE)
  add_test(NAME phasesync_consumer_pkgconfig
           COMMAND sh -c "set -e; \"$1\" -std=c++17 $(\"$2\" --cflags phasesync) \"$3\" -o \"$4\"; \"$4\""
                   sh "${CMAKE_CXX_COMPILER}" "${PHASESYNC_PKG_CONFIG_EXECUTABLE}"
                   "${_consumer_src}/main.cpp" "${_consumer_bin}/pkgconfig_consumer")
  set_tests_properties(phasesync_consumer_pkgconfig PROPERTIES
                       ENVIRONMENT "PKG_CONFIG_PATH=${_consumer_prefix}/${CMAKE_INSTALL_DATADIR}/pkgconfig"
                       FIXTURES_REQUIRED "${_consumer_installed_fixtures}"
                       TIMEOUT 300 LABELS consumer)
endif()
