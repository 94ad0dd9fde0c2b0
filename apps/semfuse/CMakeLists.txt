# The command-line tool, semfuse-cli, and `semfuse`, the small launcher users run: it applies the
# start-up environment and executes the tool (launcher/launcher.cpp says why).
file(GLOB semfuse_cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(semfuse-cli ${semfuse_cli_srcs})
target_compile_definitions(semfuse-cli PRIVATE SEMFUSE_VERSION="${PROJECT_VERSION}")
target_link_libraries(semfuse-cli PRIVATE semfuse_pipeline semfuse_core semfuse_io semfuse_fusion semfuse_mesh
                      semfuse_sim semfuse_viz semfuse_eval semfuse_nn CLI11::CLI11)
# Where `reconstruct` finds the shipped models when --model is not given (models/README.md).
target_compile_definitions(semfuse-cli PRIVATE SEMFUSE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
set_target_properties(semfuse-cli PROPERTIES INSTALL_RPATH "$ORIGIN/../../${CMAKE_INSTALL_LIBDIR}")

add_executable(semfuse launcher/launcher.cpp)
target_link_libraries(semfuse PRIVATE semfuse_core)
add_dependencies(semfuse semfuse-cli)
