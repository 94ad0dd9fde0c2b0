// `semfuse`: applies the start-up environment (core/memory.h: huge pages for malloc, passive
// OpenMP waits for `fuse`), which glibc and libgomp read only when a process starts, by
// re-executing this small program, then runs the command-line tool for the verb (tools.h):
// semfuse-cli-torchfree for the verbs without a network, semfuse-cli for the others. A tool
// re-executing itself instead would pay its loading twice; run directly, a tool re-executes
// itself the same way.
#include "../tools.h"
#include "core/memory.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

namespace {

/// The tool `name` beside this program (the build tree) or in ../libexec/semfuse (an install).
std::string toolPath(const std::string& name) {
  char self[4096];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
  std::string dir = ".";
  if (n > 0) {
    self[n] = '\0';
    dir = self;
    dir = dir.substr(0, dir.find_last_of('/'));
  }
  const std::string beside = dir + "/" + name;
  if (access(beside.c_str(), X_OK) == 0) return beside;
  return dir + "/../libexec/semfuse/" + name;
}

}  // namespace

int main(int argc, char** argv) {
  semfuse::core::applyStartupEnvironment(argv, /*passive_openmp_waits=*/argc > 1 && std::strcmp(argv[1], "fuse") == 0);
  const bool torch_free = argc > 1 && semfuse::cli::isTorchFreeVerb(argv[1]);
  const std::string cli = toolPath(torch_free ? "semfuse-cli-torchfree" : "semfuse-cli");
  execv(cli.c_str(), argv);
  std::fprintf(stderr, "semfuse: error: cannot run %s: %s\n", cli.c_str(), std::strerror(errno));
  return 127;
}
