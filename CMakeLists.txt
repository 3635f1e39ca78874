cmake_minimum_required(VERSION 3.22)
# C is declared because VTK's config (pulled in by PCL) probes MPI for C.
project(graspsim VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(GRASPSIM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(GRASPSIM_BUILD_BENCH "Build the stage benchmarks (bench/) into the CLI as `graspsim bench`" ON)
option(GRASPSIM_BUILD_PYTHON "Build the Python module graspsim (pybind11, numpy; python/)" OFF)
option(GRASPSIM_TEST_INSTALL "CTest: install into a temporary prefix and build examples/cpp against it (label install)" ON)

# Position-independent code everywhere: the libraries are linked into libgraspsim.so (the installed
# package, cmake/Install.cmake) and into the Python extension module, both shared objects. Debian's
# compiler makes position-independent executables anyway, so the programs cost nothing more.
# -fno-semantic-interposition keeps the optimiser free to inline across the libraries' own functions
# as in a non-PIC build (they are never interposed: libgraspsim.so exports graspsim:: names only).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-fno-semantic-interposition)

include(cmake/Dependencies.cmake)

# The linker: lld where the toolchain has it, else gold, else the default (GRASPSIM_LINKER=default
# keeps the default). ~65 test programs each link PCL, VTK, Bullet and assimp statically: lld links
# one in about a third of GNU ld's time (ASan build, measured), the largest part of a build's tail.
set(GRASPSIM_LINKER "auto" CACHE STRING "Linker: auto (lld, else gold, else the default), lld, gold or default")
if(NOT GRASPSIM_LINKER STREQUAL "default")
  include(CheckLinkerFlag)
  set(candidates ${GRASPSIM_LINKER})
  if(GRASPSIM_LINKER STREQUAL "auto")
    set(candidates lld gold)
  endif()
  foreach(ld ${candidates})
    check_linker_flag(CXX "-fuse-ld=${ld}" GRASPSIM_LINKER_${ld}_WORKS)
    if(GRASPSIM_LINKER_${ld}_WORKS)
      add_link_options(-fuse-ld=${ld})
      break()
    elseif(NOT GRASPSIM_LINKER STREQUAL "auto")
      message(FATAL_ERROR "GRASPSIM_LINKER=${ld}: the compiler cannot link with -fuse-ld=${ld}")
    endif()
  endforeach()
endif()
include(cmake/Layers.cmake)

add_compile_options(-Wall -Wextra)

# the layers, bottom up (docs/design.md, "Layers"): base; planner and sim side by side on it;
# pipeline above both; the benchmarks and the CLI (apps) on top, with the Python module
add_subdirectory(base)
add_subdirectory(planner)
add_subdirectory(sim)
add_subdirectory(pipeline)
if(GRASPSIM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
add_subdirectory(apps)
if(GRASPSIM_BUILD_PYTHON)
  add_subdirectory(python)
endif()
include(cmake/Install.cmake)

if(GRASPSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  # the installed package and examples/cpp built against it (label install; GRASPSIM_TEST_INSTALL)
  add_subdirectory(tests/install)
  if(GRASPSIM_BUILD_PYTHON)
    add_subdirectory(tests/python)
  endif()
endif()
