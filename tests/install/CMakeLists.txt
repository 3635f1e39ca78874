# CTest label `install`: the installed package works without the source tree (docs/api.md).
# install_cpp_example installs this build into a temporary prefix outside the source tree, builds
# examples/cpp (copied there too) against that prefix alone, runs it and checks what it prints
# (check_install.cmake). Off with -DGRASPSIM_TEST_INSTALL=OFF (the asan preset: a sanitized static
# library would need the sanitizer's flags in the example's link too).
if(NOT GRASPSIM_TEST_INSTALL)
  return()
endif()
set(python_args "")
if(GRASPSIM_BUILD_PYTHON)
  # and the installed Python module imports from PREFIX/GRASPSIM_PYTHON_INSTALL_DIR and runs examples/python
  set(python_args -DPYTHON=${Python3_EXECUTABLE} -DPYTHON_DIR=${GRASPSIM_PYTHON_INSTALL_DIR})
endif()
add_test(NAME install_cpp_example
         COMMAND ${CMAKE_COMMAND}
                 -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DVERSION=${PROJECT_VERSION}
                 -DGENERATOR=${CMAKE_GENERATOR}
                 -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
                 -DC_COMPILER=${CMAKE_C_COMPILER}
                 ${python_args}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_install.cmake)
set_tests_properties(install_cpp_example PROPERTIES LABELS install TIMEOUT 600)

# install_python (cmake --install) and install_python_pip (pip install --no-build-isolation . into a
# virtual environment): the installed Python module imported away from the source and build trees,
# and examples/python run with it (check_install_python.cmake).
if(GRASPSIM_BUILD_PYTHON)
  foreach(mode cmake pip)
    set(name install_python)
    if(mode STREQUAL "pip")
      set(name install_python_pip)
    endif()
    add_test(NAME ${name}
             COMMAND ${CMAKE_COMMAND} -DMODE=${mode} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                     -DVERSION=${PROJECT_VERSION} -DPYTHON=${Python3_EXECUTABLE}
                     -DPYTHON_DIR=${GRASPSIM_PYTHON_INSTALL_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_install_python.cmake)
    set_tests_properties(${name} PROPERTIES LABELS install TIMEOUT 600)
  endforeach()
endif()
