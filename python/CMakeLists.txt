# The Python module `graspsim` (pybind11 + numpy; docs/api.md, "Python"): python/graspsim/ (the
# package) and _graspsim (the extension, graspsim_module.cc) linking graspsim::pipeline.
# In the build tree the package is assembled in ${PROJECT_BINARY_DIR}/python (PYTHONPATH for the
# tests); `cmake --install` puts it into PREFIX/${GRASPSIM_PYTHON_INSTALL_DIR}/graspsim.
# Debian's python3: numpy, pytest and pybind11 come as its packages (scripts/install-deps.sh); a
# python3 of pyenv or a virtualenv earlier on PATH would have none of them. -DPython3_EXECUTABLE=...
# chooses another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module graspsim is built for")
endif()
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy" RESULT_VARIABLE numpy_missing OUTPUT_QUIET ERROR_QUIET)
if(numpy_missing)
  message(FATAL_ERROR "${Python3_EXECUTABLE} has no numpy (python3-numpy); the module graspsim needs it "
                      "(or -DGRASPSIM_BUILD_PYTHON=OFF)")
endif()
find_package(pybind11 2.6 REQUIRED CONFIG)
pybind11_add_module(graspsim_python MODULE graspsim_module.cc)
set_target_properties(graspsim_python PROPERTIES OUTPUT_NAME _graspsim
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/graspsim)
target_link_libraries(graspsim_python PRIVATE graspsim::pipeline graspsim::sim graspsim::planner graspsim::base)
configure_file(graspsim/__init__.py ${PROJECT_BINARY_DIR}/python/graspsim/__init__.py COPYONLY)

# Where `cmake --install` puts the package, relative to the prefix: the interpreter's own layout, so
# that it finds the module without PYTHONPATH for the usual prefixes. Debian's python3 (it reads
# dist-packages): lib/python3.X/dist-packages, on its path for PREFIX=/usr and /usr/local (the
# default prefix); another Python: lib/python3.X/site-packages, on its path for PREFIX=sys.prefix
# (a virtual environment's folder, for instance). Any other prefix: PYTHONPATH=PREFIX/<this>.
execute_process(COMMAND ${Python3_EXECUTABLE} -c
                "import sys; print('dist' if any(p.endswith('dist-packages') for p in sys.path) else 'site')"
                OUTPUT_VARIABLE python_site_kind OUTPUT_STRIP_TRAILING_WHITESPACE)
set(GRASPSIM_PYTHON_INSTALL_DIR
    lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/${python_site_kind}-packages CACHE STRING
    "Where `cmake --install` puts the graspsim Python package, relative to the prefix")
install(TARGETS graspsim_python LIBRARY DESTINATION ${GRASPSIM_PYTHON_INSTALL_DIR}/graspsim)
install(FILES graspsim/__init__.py DESTINATION ${GRASPSIM_PYTHON_INSTALL_DIR}/graspsim)
