#pragma once
/// @file The CLI verbs; each registers its subcommand and options on the app.

#include <string>

namespace CLI {
class App;
}

namespace semfuse::cli {

void registerFuseCommand(CLI::App& app);
void registerRenderCommand(CLI::App& app);
void registerEvalCommand(CLI::App& app);
void registerSimulateCommand(CLI::App& app);
void registerTrainCommand(CLI::App& app);
void registerReconstructCommand(CLI::App& app);

/// The command line this process was started with ("semfuse reconstruct --dataset …", arguments
/// with spaces or quotes single-quoted), for the outputs that record how they were made.
const std::string& invocation();
void setInvocation(int argc, char** argv);

}  // namespace semfuse::cli
