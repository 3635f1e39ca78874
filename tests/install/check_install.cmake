# cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DVERSION=... -DGENERATOR=... -DCXX_COMPILER=... -DC_COMPILER=...
#       -P check_install.cmake
# Installs BUILD_DIR into a prefix in a temporary folder outside the source tree, checks the
# installed files, builds examples/cpp (copied beside it) with CMAKE_PREFIX_PATH = that prefix only,
# and runs it. The folder is named after BUILD_DIR (the same on every run, so that ccache serves the
# example's compile again) and removed at the end when everything passed.
cmake_minimum_required(VERSION 3.22)

function(fail)
  string(JOIN "" msg ${ARGN})
  message(FATAL_ERROR "install test: ${msg}\n(left in ${WORK} for a look)")
endfunction()

# fails naming the first of `files` that has a line matching `regex` ("<file> <what>: <lines>")
function(fail_on_lines files regex what)
  foreach(f ${files})
    file(STRINGS "${f}" bad REGEX "${regex}")
    if(bad)
      fail("${f} ${what}: ${bad}")
    endif()
  endforeach()
endfunction()

function(run_checked what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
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
set(WORK "${tmp}/graspsim-install-test-${tag}")
string(FIND "${WORK}/" "${SOURCE_DIR}/" inside)
if(inside EQUAL 0)
  fail("the temporary folder ${WORK} is inside the source tree; set TMPDIR")
endif()
set(PREFIX "${WORK}/prefix")
file(REMOVE_RECURSE "${PREFIX}" "${WORK}/src")
file(MAKE_DIRECTORY "${WORK}")

# 1. install
run_checked("cmake --install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${PREFIX}")

# 2. what is installed: the public headers (no private ones, none that includes PCL, Bullet, assimp,
#    OSMesa, urdfdom or yaml-cpp), the libraries, the executable, the data, the package files;
#    nothing installed names the source or build tree
foreach(f include/graspsim/base/version.h include/graspsim/base/grasp.h include/graspsim/planner/grasp_search.h
          include/graspsim/sim/world_model.h include/graspsim/pipeline/simulate.h lib/libgraspsim.so bin/graspsim
          share/graspsim/urdf/nuaa_hand.urdf share/graspsim/models/box_6cm.stl
          share/graspsim/scenes/space_station.yaml lib/cmake/graspsim/graspsimConfig.cmake
          lib/cmake/graspsim/graspsimConfigVersion.cmake lib/cmake/graspsim/graspsimTargets.cmake)
  if(NOT EXISTS "${PREFIX}/${f}")
    fail("${PREFIX}/${f} is not installed")
  endif()
endforeach()
foreach(f planner/pcl_bridge.h planner/pcd_header.h sim/bullet_internal.h sim/vhacd_internal.h planner/align_internal.h)
  if(EXISTS "${PREFIX}/include/graspsim/${f}")
    fail("the private header ${f} is installed")
  endif()
endforeach()
file(GLOB static_libraries "${PREFIX}/lib/*.a")
if(static_libraries)
  fail("static libraries are installed: ${static_libraries}")
endif()
file(GLOB_RECURSE headers "${PREFIX}/include/graspsim/*.h")
fail_on_lines("${headers}" "^#include [<\"](pcl/|btBullet|Bullet|LinearMath/|assimp/|GL/|urdf|yaml-cpp/|VHACD)"
              "includes a private dependency")
file(GLOB_RECURSE installed_text "${PREFIX}/lib/cmake/graspsim/*.cmake" "${PREFIX}/include/graspsim/*.h")
foreach(f ${installed_text})
  file(READ "${f}" text)
  foreach(tree "${SOURCE_DIR}" "${BUILD_DIR}")
    string(FIND "${text}" "${tree}" at)
    if(NOT at EQUAL -1)
      fail("${f} names ${tree}")
    endif()
  endforeach()
endforeach()

# the package's config finds no private dependency (a CXX-only project could not load PCL's)
file(GLOB package_files "${PREFIX}/lib/cmake/graspsim/*.cmake")
fail_on_lines("${package_files}" "^[^#]*(PCL|VTK|MPI|Bullet|assimp|urdfdom|yaml-cpp|OSMesa|OpenMP|pcl_)"
              "names a private dependency")
# the installed size, for docs/api.md
file(GLOB_RECURSE installed_files "${PREFIX}/*")
set(total 0)
foreach(f ${installed_files})
  if(IS_SYMLINK "${f}")
    continue()
  endif()
  file(SIZE "${f}" size)
  math(EXPR total "${total} + ${size}")
endforeach()
file(SIZE "${PREFIX}/lib/libgraspsim.so" library_size)
math(EXPR total_mb "${total} / 1000000")
math(EXPR library_mb "${library_size} / 1000000")
message(STATUS "installed: ${total_mb} MB in all, libgraspsim.so ${library_mb} MB")

# 3. the installed executable: its version, and its data found in PREFIX/share/graspsim
run_checked("graspsim --version" "${PREFIX}/bin/graspsim" --version)
if(NOT run_out MATCHES "^graspsim ${VERSION}\n?$")
  fail("graspsim --version printed '${run_out}', not 'graspsim ${VERSION}'")
endif()
run_checked("graspsim inspect" "${PREFIX}/bin/graspsim" inspect "${PREFIX}/share/graspsim/models/box_6cm.stl")
if(NOT run_out MATCHES "\"graspsim_version\": \"${VERSION}\"")
  fail("graspsim inspect's JSON has no \"graspsim_version\": \"${VERSION}\":\n${run_out}")
endif()
run_checked("graspsim run --help" "${PREFIX}/bin/graspsim" run --help)
string(FIND "${run_out}" "${PREFIX}/share/graspsim/scenes/space_station.yaml" at)
if(at EQUAL -1)
  fail("the installed graspsim's default scene is not the installed one:\n${run_out}")
endif()

# 4. the example, copied out of the tree, configured and built against PREFIX only (a project that
#    enables CXX alone: no C compiler is given)
file(COPY "${SOURCE_DIR}/examples/cpp/" DESTINATION "${WORK}/src")
run_checked("configuring examples/cpp" ${CMAKE_COMMAND} -S "${WORK}/src" -B "${WORK}/build" -G "${GENERATOR}"
            "-DCMAKE_PREFIX_PATH=${PREFIX}" "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}"
            -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF -DCMAKE_BUILD_TYPE=)
file(READ "${WORK}/build/CMakeCache.txt" cache)
string(FIND "${cache}" "graspsim_DIR:PATH=${PREFIX}/lib/cmake/graspsim" at)
if(at EQUAL -1)
  fail("examples/cpp did not find graspsim in ${PREFIX}")
endif()
run_checked("building examples/cpp" ${CMAKE_COMMAND} --build "${WORK}/build")
file(GLOB_RECURSE build_files "${WORK}/build/*.ninja" "${WORK}/build/*.make" "${WORK}/build/*flags.make")
foreach(f ${build_files})
  file(READ "${f}" text)
  foreach(tree "${SOURCE_DIR}" "${BUILD_DIR}")
    string(FIND "${text}" "${tree}" at)
    if(NOT at EQUAL -1)
      fail("the example's build (${f}) uses ${tree}")
    endif()
  endforeach()
endforeach()

# 5. run it: the best grasp on the installed pinch scene's 6 cm box holds
run_checked("validate_grasp" "${WORK}/build/validate_grasp")
message(STATUS "validate_grasp printed:\n${run_out}")
if(NOT run_out MATCHES "graspsim ${VERSION}: 4000 points of box_6cm, 1 grasp\\(s\\) planned" OR
   NOT run_out MATCHES "trial 0: held")
  fail("validate_grasp printed:\n${run_out}")
endif()

# 6. the installed Python module (when built): imported from the prefix, the example script run with it
if(PYTHON)
  set(ENV{PYTHONPATH} "${PREFIX}/${PYTHON_DIR}")
  # (no ';' in the code: it would split the argument list)
  run_checked("import graspsim" "${PYTHON}" -c "import graspsim\nprint(graspsim.__version__, graspsim.__file__)")
  if(NOT run_out MATCHES "^${VERSION} ${PREFIX}/${PYTHON_DIR}/graspsim/__init__.py")
    fail("the installed Python module: ${run_out}")
  endif()
  run_checked("examples/python" "${PYTHON}" "${SOURCE_DIR}/examples/python/plan_and_simulate.py"
              "${PREFIX}/share/graspsim/scenes/pinch_test.yaml")
  if(NOT run_out MATCHES "trial 0: held")
    fail("examples/python/plan_and_simulate.py printed:\n${run_out}")
  endif()
endif()

file(REMOVE_RECURSE "${WORK}")
