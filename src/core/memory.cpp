#include "core/memory.h"

#include <cstdio>
#include <cstdlib>
#include <malloc.h>
#include <unistd.h>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace semfuse::core {

uint64_t availableMemoryBytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  uint64_t value_kb = 0;
  std::string unit;
  while (in >> key >> value_kb >> unit) {
    if (key == "MemAvailable:") return value_kb * 1024;
  }
  return 0;
}

void keepFreedMemory(bool one_arena) {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  if (one_arena) mallopt(M_ARENA_MAX, 1);
  // Heaps grow 64 MB at a time (address space only: untouched pages cost nothing), so that
  // growing memory is met by huge pages (glibc.malloc.hugetlb) rather than a fault per 4 kB
  // page: `fuse` on 1000 frames 33 k → 4.6 k page faults, 3 % of its wall time.
  mallopt(M_TOP_PAD, 64 << 20);
}

void applyStartupEnvironment(char** argv, bool passive_openmp_waits) {
  constexpr const char* kTunable = "glibc.malloc.hugetlb=1";
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  const std::string old_tunables = tunables ? tunables : "";
  const bool add_tunable =
      !std::getenv("SEMFUSE_NO_HUGEPAGES") && old_tunables.find("glibc.malloc.hugetlb") == std::string::npos;
  const bool add_wait_policy = passive_openmp_waits && !std::getenv("OMP_WAIT_POLICY");
  if (!add_tunable && !add_wait_policy) return;
  if (add_tunable && setenv("GLIBC_TUNABLES", (old_tunables.empty() ? kTunable : old_tunables + ":" + kTunable).c_str(), 1) != 0)
    return;
  if (add_wait_policy) setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  execv("/proc/self/exe", argv);  // returns only on failure: go on as started
  if (add_tunable) {
    if (tunables) setenv("GLIBC_TUNABLES", old_tunables.c_str(), 1); else unsetenv("GLIBC_TUNABLES");
  }
  if (add_wait_policy) unsetenv("OMP_WAIT_POLICY");
}

std::string formatBytes(uint64_t bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  double v = static_cast<double>(bytes);
  int u = 0;
  while (v >= 1024 && u < 4) {
    v /= 1024;
    ++u;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f %s", v, units[u]);
  return buf;
}

void checkAllocation(uint64_t bytes, const std::string& what) {
  const uint64_t available = availableMemoryBytes();
  if (available == 0) return;  // not Linux or unreadable: let the allocator decide
  // Keep 10 % headroom for everything else the process and the system need.
  if (bytes > available / 10 * 9)
    throw std::invalid_argument(what + " needs " + formatBytes(bytes) + " but only " +
                                formatBytes(available) +
                                " of memory is available; use a larger voxel size or smaller "
                                "bounds");
}

}  // namespace semfuse::core
