// `semfuse`: applies the start-up environment (core/memory.h: huge pages for malloc, passive
// OpenMP waits for `fuse`), which glibc and libgomp read only when a process starts, by
// re-executing this small program, then runs the command-line tool itself, `semfuse-cli`. The
// tool links LibTorch; re-executing it instead would pay its loading twice (half a second or
// more: the dynamic loader mapping and relocating it). Run directly, semfuse-cli re-executes
// itself the same way.
#include "core/memory.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

namespace {

/// semfuse-cli beside this program (the build tree) or in ../libexec/semfuse (an install).
std::string cliPath() {
  char self[4096];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
  std::string dir = ".";
  if (n > 0) {
    self[n] = '\0';
    dir = self;
    dir = dir.substr(0, dir.find_last_of('/'));
  }
  const std::string beside = dir + "/semfuse-cli";
  if (access(beside.c_str(), X_OK) == 0) return beside;
  return dir + "/../libexec/semfuse/semfuse-cli";
}

}  // namespace

int main(int argc, char** argv) {
  semfuse::core::applyStartupEnvironment(argv, /*passive_openmp_waits=*/argc > 1 && std::strcmp(argv[1], "fuse") == 0);
  const std::string cli = cliPath();
  execv(cli.c_str(), argv);
  std::fprintf(stderr, "semfuse: error: cannot run %s: %s\n", cli.c_str(), std::strerror(errno));
  return 127;
}
