# The evaluation archive's cost per lookup and append against an oracle run
# (docs/archive.md):  ./build/benchmarks/archive_cost [records]
add_executable(archive_cost ${CMAKE_CURRENT_LIST_DIR}/archive_cost.cpp)
target_link_libraries(archive_cost PRIVATE flextune::flextune)
target_compile_options(archive_cost PRIVATE -Wall -Wextra)
