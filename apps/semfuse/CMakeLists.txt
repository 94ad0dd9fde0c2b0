# The command-line tools and `semfuse`, the small launcher users run: it applies the start-up
# environment and executes the tool for the verb (launcher/launcher.cpp, tools.h say why):
# semfuse-cli has every verb and links LibTorch; semfuse-cli-torchfree has the verbs that run
# no network and does not.
set(network_verb_srcs reconstruct_command.cpp train_command.cpp training_options.cpp)
file(GLOB cli_srcs CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM cli_srcs main.cpp ${network_verb_srcs})
add_library(semfuse_cli_verbs OBJECT ${cli_srcs})
target_link_libraries(semfuse_cli_verbs PUBLIC semfuse_pipeline CLI11::CLI11)
target_compile_definitions(semfuse_cli_verbs PUBLIC SEMFUSE_VERSION="${PROJECT_VERSION}")

add_executable(semfuse-cli-torchfree main.cpp)
target_link_libraries(semfuse-cli-torchfree PRIVATE semfuse_cli_verbs)

add_executable(semfuse-cli main.cpp ${network_verb_srcs})
target_link_libraries(semfuse-cli PRIVATE semfuse_cli_verbs semfuse_learned)
target_compile_definitions(semfuse-cli PRIVATE SEMFUSE_NETWORK_VERBS)
# Where `reconstruct` finds the shipped models when --model is not given (models/README.md).
target_compile_definitions(semfuse-cli PRIVATE SEMFUSE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
set_target_properties(semfuse-cli semfuse-cli-torchfree PROPERTIES INSTALL_RPATH "$ORIGIN/../../${CMAKE_INSTALL_LIBDIR}")

add_executable(semfuse launcher/launcher.cpp)
target_link_libraries(semfuse PRIVATE semfuse_core)
add_dependencies(semfuse semfuse-cli semfuse-cli-torchfree)
