cmake_minimum_required(VERSION 3.20)
project(flextune VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FLEXTUNE_BUILD_TESTS "Build the test suite" ON)
option(FLEXTUNE_BUILD_BENCHMARKS "Build the benchmarks (needs Google Benchmark)" ON)
set(FLEXTUNE_SANITIZE "" CACHE STRING "Sanitizers, e.g. address,undefined")

if(FLEXTUNE_SANITIZE)
  add_compile_options(-fsanitize=${FLEXTUNE_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${FLEXTUNE_SANITIZE})
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED COMPONENTS cvodes arkode nvecserial sunmatrixdense sunlinsoldense)
# Debian ships two NLopt configs (C and C++ builds); either serves nlopt.hpp, and
# NLOPT_LIBRARIES names the target of whichever was found.
find_package(NLopt 2.7 REQUIRED)
find_package(Ceres 2.1 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)
# The MPI evaluation farm (docs/scale-out.md) is optional: on when Open MPI is found; the
# plain build, without it, runs the same commands on threads.
find_package(MPI COMPONENTS CXX QUIET)
option(FLEXTUNE_WITH_MPI "Build the MPI evaluation farm (needs MPI, e.g. libopenmpi-dev)" ${MPI_CXX_FOUND})
if(FLEXTUNE_WITH_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "FLEXTUNE_WITH_MPI is ON but no MPI was found (scripts/setup.sh installs Open MPI)")
endif()
message(STATUS "flextune: MPI evaluation farm ${FLEXTUNE_WITH_MPI}")

add_subdirectory(lib)
add_subdirectory(apps)

if(FLEXTUNE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(FLEXTUNE_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()

# Installation: headers, the static library and an exported CMake package, so that
# find_package(flextune) gives flextune::flextune (examples/tune_example uses it).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS flextune flextune_cli EXPORT flextuneTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY lib/flextune DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.hpp")
install(EXPORT flextuneTargets NAMESPACE flextune::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/flextune)
configure_package_config_file(cmake/flextuneConfig.cmake.in
  ${PROJECT_BINARY_DIR}/flextuneConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/flextune)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/flextuneConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/flextuneConfig.cmake
  ${PROJECT_BINARY_DIR}/flextuneConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/flextune)
