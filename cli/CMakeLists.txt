# The one CLI binary, build/aquatof, dispatching subcommands to the libraries.
# The demo's scene is scenes/pool_wall.yaml, embedded so that `aquatof demo` runs anywhere.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/scenes/pool_wall.yaml)
file(READ ${CMAKE_SOURCE_DIR}/scenes/pool_wall.yaml AQUATOF_DEMO_SCENE)
file(WRITE ${CMAKE_BINARY_DIR}/generated/aquatof_demo_scene.h.in
     "#pragma once\ninline constexpr const char* kDemoSceneYaml = R\"aquatof(@AQUATOF_DEMO_SCENE@)aquatof\";\n")
configure_file(${CMAKE_BINARY_DIR}/generated/aquatof_demo_scene.h.in
               ${CMAKE_BINARY_DIR}/generated/aquatof_demo_scene.h @ONLY)

file(GLOB AQUATOF_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(aquatof ${AQUATOF_CLI_SOURCES})
target_include_directories(aquatof PRIVATE ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(aquatof PRIVATE aquatof_recon aquatof_sim aquatof_core CLI11::CLI11 TBB::tbb)
# aquatof score and aquatof snapshot (score/: distances, heatmap PLY with colours).
target_link_libraries(aquatof PRIVATE aquatof_score)
set_target_properties(aquatof PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
aquatof_target_warnings(aquatof)
