# cmake -DMODE=cmake|pip -DBUILD_DIR=... -DSOURCE_DIR=... -DVERSION=... -DPYTHON=... -DPYTHON_DIR=...
#       -P check_install_python.cmake
# The installed Python module graspsim, away from the source and build trees (docs/api.md, "Python"):
#   MODE=cmake: `cmake --install BUILD_DIR --prefix P`; the module imported by a Python that has
#               only P/PYTHON_DIR added to its path (-E: no PYTHONPATH, -s: no user site), then
#               examples/python/plan_and_simulate.py run with it from a folder outside both trees.
#   MODE=pip:   `pip install --no-build-isolation --no-index .` into a fresh virtual environment
#               (--system-site-packages: Debian's numpy), setup.py taking the extension of BUILD_DIR
#               (GRASPSIM_BUILD_DIR); then `import graspsim` with no PYTHONPATH from a folder outside
#               both trees, and the example again.
# The temporary folder is named after BUILD_DIR and MODE and removed when everything passed.
cmake_minimum_required(VERSION 3.22)

function(fail)
  string(JOIN "" msg ${ARGN})
  message(FATAL_ERROR "install test (${MODE}): ${msg}\n(left in ${WORK} for a look)")
endfunction()

function(run_checked what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
                  WORKING_DIRECTORY "${WORK}")
  if(NOT rc EQUAL 0)
    fail("${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(run_out "${out}" PARENT_SCOPE)
endfunction()

if(DEFINED ENV{TMPDIR} AND IS_DIRECTORY "$ENV{TMPDIR}")
  set(tmp "$ENV{TMPDIR}")
else()
  set(tmp /tmp)
endif()
string(MD5 tag "${BUILD_DIR}")
string(SUBSTRING "${tag}" 0 12 tag)
set(WORK "${tmp}/graspsim-install-python-${MODE}-${tag}")
foreach(tree "${SOURCE_DIR}" "${BUILD_DIR}")
  string(FIND "${WORK}/" "${tree}/" inside)
  if(inside EQUAL 0)
    fail("the temporary folder ${WORK} is inside ${tree}; set TMPDIR")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
unset(ENV{PYTHONPATH})
set(ENV{PYTHONDONTWRITEBYTECODE} 1)

if(MODE STREQUAL "cmake")
  set(PREFIX "${WORK}/prefix")
  set(SITE "${PREFIX}/${PYTHON_DIR}")
  run_checked("cmake --install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${PREFIX}")
  foreach(f graspsim/__init__.py)
    if(NOT EXISTS "${SITE}/${f}")
      fail("${SITE}/${f} is not installed")
    endif()
  endforeach()
  file(GLOB so "${SITE}/graspsim/_graspsim*.so")
  if(NOT so)
    fail("no ${SITE}/graspsim/_graspsim*.so installed")
  endif()
  # (no ';' in the code: it would split the argument list)
  run_checked("import graspsim" "${PYTHON}" -E -s -c
              "import sys\nsys.path.insert(0, sys.argv[1])\nimport graspsim\nprint(graspsim.__version__, graspsim.__file__)\nprint(sorted(graspsim.__all__))"
              "${SITE}")
  if(NOT run_out MATCHES "^${VERSION} ${SITE}/graspsim/__init__.py\n")
    fail("the installed Python module: ${run_out}")
  endif()
  if(NOT run_out MATCHES "'align'" OR NOT run_out MATCHES "'extract'" OR NOT run_out MATCHES "'simulate'")
    fail("the installed Python module lacks functions: ${run_out}")
  endif()
  # the example, with only the prefix's site-packages added (besides the interpreter's own, for numpy)
  set(ENV{PYTHONPATH} "${SITE}")
  run_checked("examples/python" "${PYTHON}" -s "${SOURCE_DIR}/examples/python/plan_and_simulate.py"
              "${PREFIX}/share/graspsim/scenes/pinch_test.yaml")
elseif(MODE STREQUAL "pip")
  # setup.py, pyproject.toml, the version's CMakeLists.txt and the package, copied out of the tree
  # (pip builds in the folder it is given: the source tree stays as it is)
  file(COPY "${SOURCE_DIR}/setup.py" "${SOURCE_DIR}/pyproject.toml" "${SOURCE_DIR}/CMakeLists.txt"
       DESTINATION "${WORK}/src")
  file(COPY "${SOURCE_DIR}/python/graspsim" DESTINATION "${WORK}/src/python")
  run_checked("python3 -m venv" "${PYTHON}" -m venv --system-site-packages "${WORK}/venv")
  set(ENV{GRASPSIM_BUILD_DIR} "${BUILD_DIR}")
  run_checked("pip install" "${WORK}/venv/bin/python" -m pip install --no-build-isolation --no-index
              --disable-pip-version-check "${WORK}/src")
  unset(ENV{GRASPSIM_BUILD_DIR})
  file(REMOVE_RECURSE "${WORK}/src")
  run_checked("import graspsim" "${WORK}/venv/bin/python" -s -c
              "import graspsim\nprint(graspsim.__version__, graspsim.__file__)")
  if(NOT run_out MATCHES "^${VERSION} ${WORK}/venv/lib/python3[.0-9]*/site-packages/graspsim/__init__.py")
    fail("the pip-installed Python module: ${run_out}")
  endif()
  run_checked("examples/python" "${WORK}/venv/bin/python" -s "${SOURCE_DIR}/examples/python/plan_and_simulate.py"
              "${SOURCE_DIR}/scenes/pinch_test.yaml")
else()
  fail("MODE must be cmake or pip, not '${MODE}'")
endif()
message(STATUS "examples/python/plan_and_simulate.py printed:\n${run_out}")
if(NOT run_out MATCHES "trial 0: held")
  fail("examples/python/plan_and_simulate.py printed:\n${run_out}")
endif()

file(REMOVE_RECURSE "${WORK}")
