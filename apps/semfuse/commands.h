#pragma once
/// @file The CLI verbs; each registers its subcommand and options on the app.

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

}  // namespace semfuse::cli
