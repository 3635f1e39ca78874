# CTest label `python`: the pytest suite of the Python module (tests/python/test_graspsim.py) and
# examples/python/plan_and_simulate.py, both against the module in the build tree.
# (no __pycache__ written into the source tree)
set(env "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "GRASPSIM_SOURCE_DIR=${PROJECT_SOURCE_DIR}" PYTHONDONTWRITEBYTECODE=1)
add_test(NAME python_graspsim
         COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_graspsim.py)
add_test(NAME python_example
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/plan_and_simulate.py
                 ${PROJECT_SOURCE_DIR}/scenes/pinch_test.yaml)
set_tests_properties(python_graspsim python_example PROPERTIES LABELS python ENVIRONMENT "${env}" TIMEOUT 300)
set_tests_properties(python_example PROPERTIES PASS_REGULAR_EXPRESSION "trial 0: held")
