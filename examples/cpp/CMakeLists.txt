# A program outside graspsim's build that uses the installed package (docs/api.md):
#   cmake -S examples/cpp -B build/example -DCMAKE_PREFIX_PATH=/where/graspsim/is/installed
#   cmake --build build/example && build/example/validate_grasp
cmake_minimum_required(VERSION 3.22)
# CXX alone, as most C++ projects are: the package needs no C (libgraspsim.so keeps PCL, and the VTK
# and MPI configs PCL's would load, to itself)
project(graspsim_example LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(graspsim 0.2 REQUIRED)

add_executable(validate_grasp validate_grasp.cc)
target_link_libraries(validate_grasp PRIVATE graspsim::planner graspsim::sim graspsim::pipeline)
# the installed scenes, models and hand (the default scene of the program)
target_compile_definitions(validate_grasp PRIVATE GRASPSIM_DATA_DIR="${graspsim_DATA_DIR}")
