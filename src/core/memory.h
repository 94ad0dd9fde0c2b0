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
/// on 4 MB costs ~10× more without it), and has its heaps grow in large steps. `one_arena`: every
/// thread allocates from the main heap rather than an arena of its own, so that memory one
/// thread frees is what another reuses (`fuse` decodes frames on one thread and frees them on
/// another: peak memory 0.28 → 0.23 GiB on 1000 frames, fewer fresh pages). Call once at
/// start-up, before the first allocation and thread.
void keepFreedMemory(bool one_arena = false);

/// Settings that glibc and libgomp read only when a process starts, applied by re-executing the
/// program once with them added to its environment. Call first thing in main(); returns normally
/// when they are already there or re-executing fails.
/// - glibc.malloc.hugetlb=1 in GLIBC_TUNABLES (unless SEMFUSE_NO_HUGEPAGES is set): malloc backed
///   by transparent huge pages where the kernel offers them on request (transparent_hugepage =
///   madvise, Debian's default). First touches of fresh 4 KiB pages dominate whole-scene
///   inference on VMs: on the reference machine they took 33 of 68 s outside the iterations for
///   15 M voxels (docs/benchmarks.md).
/// - With `passive_openmp_waits`, OMP_WAIT_POLICY=PASSIVE unless the user set it: idle OpenMP
///   workers sleep instead of spinning. For fusion, whose frame-decoding threads run beside the
///   integration's OpenMP loops and lose the cores to spinning workers (`fuse` of 1000 frames:
///   15.5–16.1 s against 18.2–18.7 s); not for the networks, whose many short parallel regions
///   lose 10–15 % of their convolution throughput to the wake-ups.
void applyStartupEnvironment(char** argv, bool passive_openmp_waits);

/// Human-readable size, e.g. "1.5 GiB".
std::string formatBytes(uint64_t bytes);

}  // namespace semfuse::core
