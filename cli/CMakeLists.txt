# The one CLI binary, build/aquatof, dispatching subcommands to the libraries.
add_executable(aquatof main.cpp)
target_link_libraries(aquatof PRIVATE aquatof_sim aquatof_core CLI11::CLI11 TBB::tbb)
set_target_properties(aquatof PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
aquatof_target_warnings(aquatof)
