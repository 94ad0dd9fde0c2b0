#include "io/internal/opencv_codecs.h"

#include "core/error.h"

#include <dlfcn.h>

#include <string>

namespace semfuse::io::internal {

namespace {

struct Loaded {
  const OpenCvCodecs* codecs = nullptr;
  std::string error;
};

/// The plugin lies beside the library this function is in, in the build tree and installed.
Loaded load() {
  Loaded out;
  Dl_info self{};
  if (!dladdr(reinterpret_cast<const void*>(&load), &self) || !self.dli_fname) {
    out.error = "cannot locate libsemfuse_io";
    return out;
  }
  std::string dir = self.dli_fname;
  const size_t slash = dir.find_last_of('/');
  dir = slash == std::string::npos ? "." : dir.substr(0, slash);
  const std::string plugin = dir + "/libsemfuse_opencv_codecs.so";
  void* handle = dlopen(plugin.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = dlerror();
    out.error = why ? why : "cannot load " + plugin;
    return out;
  }
  using Entry = const OpenCvCodecs* (*)();
  const auto entry = reinterpret_cast<Entry>(dlsym(handle, "semfuseOpenCvCodecs"));
  if (!entry) {
    out.error = plugin + " has no entry point semfuseOpenCvCodecs";
    return out;
  }
  out.codecs = entry();
  return out;
}

}  // namespace

const OpenCvCodecs& openCvCodecs(const std::string& path) {
  static const Loaded loaded = load();  // the handle stays open for the process
  if (!loaded.codecs) throw core::IoError(path, "cannot load OpenCV's image codecs: " + loaded.error);
  return *loaded.codecs;
}

}  // namespace semfuse::io::internal
