#pragma once
/// @file Guard against volumes that cannot fit in memory.

#include <cstdint>
#include <string>

namespace semfuse::core {

/// Bytes of memory the kernel reports as available (MemAvailable), or 0 if unknown.
uint64_t availableMemoryBytes();

/// Throws std::invalid_argument naming `what` when `bytes` exceeds the available memory
/// (less a safety margin), so that a too-large grid fails up front instead of being killed.
void checkAllocation(uint64_t bytes, const std::string& what);

/// Keeps glibc from returning freed memory to the kernel (no mmap for large blocks, no trimming),
/// so that the large volumes allocated and freed per stage reuse pages that are already mapped
/// instead of page-faulting fresh ones (on this project's 2-core VM an allocating element-wise op
/// on 4 MB costs ~10× more without it). Call once at start-up, before the first allocation.
void keepFreedMemory();

/// Backs malloc with transparent huge pages where the kernel offers them on request
/// (transparent_hugepage = madvise, Debian's default): re-executes the program once with glibc's
/// tunable glibc.malloc.hugetlb=1 added to GLIBC_TUNABLES (tunables are read only at start-up).
/// Why: first touches of fresh 4 KiB pages dominate whole-scene inference on VMs — on the
/// reference machine they took 33 of 68 s outside the iterations for 15 M voxels
/// (docs/benchmarks.md). Returns normally (doing nothing) when the tunable is already set, when
/// SEMFUSE_NO_HUGEPAGES is set, or when re-executing fails. Call first thing in main().
void useTransparentHugePages(char** argv);

/// Human-readable size, e.g. "1.5 GiB".
std::string formatBytes(uint64_t bytes);

}  // namespace semfuse::core
