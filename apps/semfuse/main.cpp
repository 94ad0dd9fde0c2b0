// The command-line tools semfuse-cli (every verb) and semfuse-cli-torchfree (the verbs without
// a network, tools.h): one subcommand per verb; library errors are caught once here and
// reported as one line with a non-zero exit.
#include "commands.h"

#include "core/error.h"
#include "core/memory.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

namespace semfuse::cli {
namespace {
std::string invocation_text;
}

const std::string& invocation() { return invocation_text; }

void setInvocation(int argc, char** argv) {
  invocation_text = "semfuse";
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg.empty() || arg.find_first_of(" \t'\"\\$") != std::string::npos) {
      std::string quoted = "'";
      for (char c : arg) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
      arg = quoted + "'";
    }
    invocation_text += " " + arg;
  }
}

}  // namespace semfuse::cli

int main(int argc, char** argv) {
  // `fuse` decodes frames on threads beside its OpenMP loops (core/memory.h says why it matters).
  const std::string verb = argc > 1 ? argv[1] : "";
  semfuse::core::applyStartupEnvironment(argv, /*passive_openmp_waits=*/verb == "fuse");
  // The verbs that run a network keep glibc's per-thread arenas for LibTorch's threads.
  semfuse::core::keepFreedMemory(/*one_arena=*/verb != "train" && verb != "reconstruct");
  semfuse::cli::setInvocation(argc, argv);

  CLI::App app{"semfuse " SEMFUSE_VERSION
               " — learned semantic multi-sensor depth map fusion.\n"
               "Run 'semfuse <verb> --help' for a verb's options and examples."};
  app.require_subcommand(1);
  app.set_version_flag("--version", SEMFUSE_VERSION);
  // The torch-free verbs (tools.h) in both tools, the network verbs in semfuse-cli only.
  semfuse::cli::registerFuseCommand(app);
  semfuse::cli::registerRenderCommand(app);
  semfuse::cli::registerEvalCommand(app);
  semfuse::cli::registerSimulateCommand(app);
#ifdef SEMFUSE_NETWORK_VERBS
  semfuse::cli::registerTrainCommand(app);
  semfuse::cli::registerReconstructCommand(app);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const semfuse::core::IoError& e) {
    std::fprintf(stderr, "semfuse: error: %s\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "semfuse: error: out of memory (try a larger --voxel-size)\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "semfuse: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
