file(GLOB flextune_cli_sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/flextune/*.cpp")
add_executable(flextune_cli ${flextune_cli_sources})
set_target_properties(flextune_cli PROPERTIES OUTPUT_NAME flextune
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_compile_options(flextune_cli PRIVATE -Wall -Wextra)
target_link_libraries(flextune_cli PRIVATE flextune::flextune CLI11::CLI11)
# --version prints the project's version.
target_compile_definitions(flextune_cli PRIVATE FLEXTUNE_VERSION="${PROJECT_VERSION}")
if(FLEXTUNE_WITH_MPI)
  target_link_libraries(flextune_cli PRIVATE flextune_mpi)
endif()
