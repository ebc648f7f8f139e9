# A user's project with an objective of its own: builds against an installed flextune.
#   cmake --install build --prefix /some/prefix
#   cmake -S examples/custom_objective -B build-custom -DCMAKE_PREFIX_PATH=/some/prefix
cmake_minimum_required(VERSION 3.20)
project(custom_objective LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
find_package(flextune REQUIRED)
add_executable(custom_objective custom_objective.cpp)
target_compile_options(custom_objective PRIVATE -Wall -Wextra)
target_link_libraries(custom_objective PRIVATE flextune::flextune)
