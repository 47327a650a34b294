# The Python module `phasesync` (docs/python.md): the package python/phasesync/ plus the pybind11
# extension phasesync._core, built against Debian's /usr/bin/python3.
#
# Build tree: ${PROJECT_BINARY_DIR}/python holds the importable package
#   PYTHONPATH=build/python /usr/bin/python3 -c "import phasesync"
# Install: ${PHASESYNC_PYTHON_INSTALL_DIR}/phasesync, a site-packages-style path relative to the
# prefix (lib/python3.X/site-packages by default).
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
find_package(pybind11 2.6 CONFIG REQUIRED)

set(PHASESYNC_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages" CACHE STRING
    "Install directory of the phasesync Python package, relative to the prefix")
set(PHASESYNC_PYTHON_PACKAGE_DIR "${PROJECT_BINARY_DIR}/python/phasesync")

set(PHASESYNC_PYTHON_SOURCES src/module.cpp src/bind_library.cpp src/bind_batched.cpp)
if(TARGET phasesync_sim)
  list(APPEND PHASESYNC_PYTHON_SOURCES src/bind_sim.cpp)
endif()
# NO_EXTRAS: no -flto (a whole-program link of the simulator took minutes) and no strip.
pybind11_add_module(phasesync_python MODULE NO_EXTRAS ${PHASESYNC_PYTHON_SOURCES})
set_target_properties(phasesync_python PROPERTIES OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY "${PHASESYNC_PYTHON_PACKAGE_DIR}")
# sim/include for actuator.hpp (Eq. 7, header-only) even when the simulator is not built.
target_include_directories(phasesync_python PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src"
  "${PROJECT_SOURCE_DIR}/sim/include")
target_link_libraries(phasesync_python PRIVATE phasesync::phasesync phasesync_project_options)
# Where the module looks for the shipped data (the gait CSV): the source tree, then the install.
target_compile_definitions(phasesync_python PRIVATE
  PHASESYNC_SOURCE_DATA_DIR="${PHASESYNC_DATA_DIR}"
  PHASESYNC_INSTALL_DATA_DIR="${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/phasesync/data"
  PHASESYNC_VERSION="${PROJECT_VERSION}")
if(TARGET phasesync_sim)
  # The static simulator library goes into a shared module, so it is built position-independent.
  set_property(TARGET phasesync_sim PROPERTY POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(phasesync_python PRIVATE phasesync_sim)
  target_compile_definitions(phasesync_python PRIVATE PHASESYNC_PYTHON_WITH_SIM=1)
endif()

# The pure-Python part of the package, copied next to the extension.
file(GLOB PHASESYNC_PYTHON_FILES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/phasesync/*.py")
foreach(f ${PHASESYNC_PYTHON_FILES})
  get_filename_component(name "${f}" NAME)
  configure_file("${f}" "${PHASESYNC_PYTHON_PACKAGE_DIR}/${name}" COPYONLY)
endforeach()

if(PHASESYNC_INSTALL)
  install(TARGETS phasesync_python LIBRARY DESTINATION "${PHASESYNC_PYTHON_INSTALL_DIR}/phasesync")
  install(FILES ${PHASESYNC_PYTHON_FILES} DESTINATION "${PHASESYNC_PYTHON_INSTALL_DIR}/phasesync")
endif()

# The C++ side of tests/python/test_same_numbers.py (hex-float outputs of the library's objects).
add_executable(phasesync_python_reference "${PROJECT_SOURCE_DIR}/tests/python/reference_steps.cpp")
target_include_directories(phasesync_python_reference PRIVATE "${PROJECT_SOURCE_DIR}/sim/include")
target_link_libraries(phasesync_python_reference PRIVATE phasesync::phasesync
  phasesync_project_options)
target_compile_definitions(phasesync_python_reference PRIVATE
  PHASESYNC_DATA_DIR="${PHASESYNC_DATA_DIR}")
set_target_properties(phasesync_python_reference PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/python")

# pytest over tests/python as one CTest (label python); scripts/test.sh runs it after ctest.
if(PROJECT_IS_TOP_LEVEL)
  add_test(NAME python_pytest
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${PROJECT_SOURCE_DIR}/tests/python
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set(PHASESYNC_PYTEST_ENV "PYTHONPATH=${PROJECT_BINARY_DIR}/python"
    "PHASESYNC_BUILD_DIR=${PROJECT_BINARY_DIR}")
  set_tests_properties(python_pytest PROPERTIES LABELS python ENVIRONMENT "${PHASESYNC_PYTEST_ENV}")
endif()
