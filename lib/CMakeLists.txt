# One static library; each module is a folder under flextune/ with its headers and
# sources side by side. Sources are listed per module so a new file is a visible change.
set(FLEXTUNE_MODULES plant control sim criterion io util data surrogate tune adaptive
    CACHE STRING "library modules to build (all, unless working on a subset)")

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
