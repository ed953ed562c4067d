# The Python module `edac` (docs/python.md): the extension edac._edac over the engine, and
# the pure-Python package around it, laid out in ${CMAKE_BINARY_DIR}/python so that
# PYTHONPATH=build/python imports it from the build tree; `cmake --install` puts the same
# package into Debian's Python site directory under the prefix.

if(EDAC_SANITIZE)
  # An ASan-instrumented extension cannot be loaded by an uninstrumented python3.
  message(STATUS "edac Python module: not built in a sanitizer build")
  return()
endif()
# Debian's python3 (the one python3-numpy and python3-pytest install into), not another on PATH.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
if(Python3_FOUND)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "edac Python module: not built (needs pybind11-dev, python3-dev and python3-numpy; "
                 "-DEDAC_PYTHON=OFF silences this)")
  return()
endif()
message(STATUS "edac Python module: building for Python ${Python3_VERSION} (pybind11 ${pybind11_VERSION})")

# The engine goes into a shared object.
set_target_properties(edac_engine PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(EDAC_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)
# NO_EXTRAS: no link-time optimisation (the engine is not built for it) and no stripping.
pybind11_add_module(edac_python MODULE NO_EXTRAS
  src/module.cpp
  src/errors.cpp
  src/arrays.cpp
  src/envs.cpp
  src/vector_env.cpp
  src/datasets.cpp
  src/policies.cpp
  src/training.cpp
)
set_target_properties(edac_python PROPERTIES OUTPUT_NAME _edac LIBRARY_OUTPUT_DIRECTORY ${EDAC_PYTHON_DIR}/edac)
target_compile_options(edac_python PRIVATE ${EDAC_WARNINGS} ${EDAC_ARCH_FLAGS})
target_link_libraries(edac_python PRIVATE edac_engine edac_render)

# The pure-Python parts, copied beside the extension (configure_file re-copies on change).
set(EDAC_PYTHON_SOURCES edac/__init__.py edac/spaces.py edac/envs.py edac/training.py
  edac/compat/__init__.py edac/compat/gym.py edac/compat/gym_wrappers.py edac/compat/d4rl.py edac/compat/corl.py)
foreach(file ${EDAC_PYTHON_SOURCES})
  configure_file(${file} ${EDAC_PYTHON_DIR}/${file} COPYONLY)
endforeach()

# Debian's site directory: /usr/lib/python3/dist-packages for the system prefix, else
# <prefix>/lib/python3.X/dist-packages (on sys.path for /usr/local).
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(EDAC_PYTHON_INSTALL_DEFAULT lib/python3/dist-packages)
else()
  set(EDAC_PYTHON_INSTALL_DEFAULT lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
endif()
set(EDAC_PYTHON_INSTALL_DIR ${EDAC_PYTHON_INSTALL_DEFAULT} CACHE STRING
  "Where cmake --install puts the edac Python package, relative to the prefix")
install(TARGETS edac_python LIBRARY DESTINATION ${EDAC_PYTHON_INSTALL_DIR}/edac)
install(DIRECTORY ${EDAC_PYTHON_DIR}/edac/ DESTINATION ${EDAC_PYTHON_INSTALL_DIR}/edac
  FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)

# A C++ reference for the Python tests: the env stepped directly, for bit-identical trajectories.
add_executable(env_trajectory tests/env_trajectory.cpp)
target_compile_options(env_trajectory PRIVATE ${EDAC_WARNINGS} ${EDAC_ARCH_FLAGS})
target_link_libraries(env_trajectory PRIVATE edac_engine)

# pytest (Debian's python3-pytest) on the module, from CTest.
add_test(NAME python_bindings COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${EDAC_PYTHON_DIR}
  EDAC_BINARY=$<TARGET_FILE:edac> EDAC_ENV_TRAJECTORY=$<TARGET_FILE:env_trajectory> EDAC_SOURCE_DIR=${CMAKE_SOURCE_DIR}
  EDAC_BUILD_DIR=${CMAKE_BINARY_DIR} EDAC_CMAKE=${CMAKE_COMMAND}
  ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
set_tests_properties(python_bindings PROPERTIES TIMEOUT 300)
