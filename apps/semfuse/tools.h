#pragma once
/// @file Which of the two tools runs a verb. The verbs that run no network go to
/// semfuse-cli-torchfree, which does not link LibTorch: loading it took half a second, most of
/// such a command's start-up. The network verbs, `--help` and `--version` go to semfuse-cli,
/// which has every verb. The launcher (`semfuse`) picks by the verb.

#include <cstring>

namespace semfuse::cli {

inline constexpr const char* kTorchFreeVerbs[] = {"fuse", "simulate", "render", "eval"};

inline bool isTorchFreeVerb(const char* verb) {
  for (const char* v : kTorchFreeVerbs)
    if (std::strcmp(v, verb) == 0) return true;
  return false;
}

}  // namespace semfuse::cli
