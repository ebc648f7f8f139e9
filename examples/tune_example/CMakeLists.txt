# A user's project: builds against an installed flextune.
#   cmake --install build --prefix /some/prefix
#   cmake -S examples/tune_example -B build-example -DCMAKE_PREFIX_PATH=/some/prefix
cmake_minimum_required(VERSION 3.20)
project(tune_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
find_package(flextune REQUIRED)
add_executable(tune_example tune_example.cpp)
target_link_libraries(tune_example PRIVATE flextune::flextune)
