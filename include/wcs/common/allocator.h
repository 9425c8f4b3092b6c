#pragma once
// Keeps freed heap memory in the process instead of returning it to the system at every free.
//
// Eigen's matrix products put their packing buffers on the heap when a block exceeds
// EIGEN_STACK_ALLOCATION_LIMIT (128 KiB: with 64-unit layers, batches above 256 columns) and
// free them at the end of every product. glibc serves such sizes with mmap or trims them off
// the heap on free, so every product page-faulted fresh memory: the MLP benchmark at 400-600
// columns ran 4x slower than at 250 or 1000 (docs/performance.md). A fixed mmap threshold of
// 64 MiB and a trim threshold of 128 MiB keep those buffers. Called once by the programs'
// main (wcs, the benchmarks); a library user may call it too. No effect without glibc.

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace wcs {

inline void KeepFreedMemory() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 128 << 20);
#endif
}

}  // namespace wcs
