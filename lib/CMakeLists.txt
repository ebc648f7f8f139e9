# One static library; each module is a folder under flextune/ with its headers and
# sources side by side. Sources are listed per module so a new file is a visible change.
set(FLEXTUNE_MODULES plant control sim criterion io util archive data surrogate tune adaptive
    CACHE STRING "library modules to build (all, unless working on a subset)")
# tune archives its oracle runs: a build folder configured before the archive module
# existed (its cached list lacks it) still gets it.
if("tune" IN_LIST FLEXTUNE_MODULES AND NOT "archive" IN_LIST FLEXTUNE_MODULES)
  list(APPEND FLEXTUNE_MODULES archive)
endif()

set(flextune_sources "")
foreach(module IN LISTS FLEXTUNE_MODULES)
  file(GLOB module_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/flextune/${module}/*.cpp")
  list(APPEND flextune_sources ${module_sources})
endforeach()

add_library(flextune STATIC ${flextune_sources})
add_library(flextune::flextune ALIAS flextune)
target_include_directories(flextune PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include>)
target_compile_options(flextune PRIVATE -Wall -Wextra)
target_link_libraries(flextune
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE SUNDIALS::cvodes SUNDIALS::arkode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense
          SUNDIALS::sunlinsoldense ${NLOPT_LIBRARIES} Ceres::ceres)
set_target_properties(flextune PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The fast oracle and its batch (util/lanes.hpp says why): no contraction of a·b + c into
# an FMA, so that a lane of the batch rounds as the single run does whatever the target
# (AVX-512 has FMA, the default x86-64 target has not); errno is never read, so √ and the
# comparisons vectorise.
set(flextune_lane_sources
  ${CMAKE_CURRENT_SOURCE_DIR}/flextune/sim/batch_oracle.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/flextune/sim/batch_kernel_baseline.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/flextune/sim/batch_kernel_avx2.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/flextune/sim/batch_kernel_avx512.cpp)
set_source_files_properties(
  ${CMAKE_CURRENT_SOURCE_DIR}/flextune/sim/fast_oracle.cpp ${flextune_lane_sources}
  PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno")
# Packs of 8 doubles pass by value only between functions inlined into one another, so the
# ABI note GCC gives for them (it differs with and without AVX-512) never applies.
set_property(SOURCE ${flextune_lane_sources} APPEND PROPERTY COMPILE_OPTIONS -Wno-psabi)

# The MPI evaluation farm, a library of its own so that the core library (and everything
# built against the installed package) needs no MPI.
if(FLEXTUNE_WITH_MPI)
  add_library(flextune_mpi STATIC ${CMAKE_CURRENT_SOURCE_DIR}/flextune/farm/mpi_farm.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/flextune/farm/mpi_run_farm.cpp)
  target_compile_options(flextune_mpi PRIVATE -Wall -Wextra)
  target_link_libraries(flextune_mpi PUBLIC flextune MPI::MPI_CXX)
  target_compile_definitions(flextune_mpi PUBLIC FLEXTUNE_WITH_MPI=1)
endif()
