#include "autograd/allocator.h"

#include <climits>
#include <cstdlib>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace autograd {

// Note [malloc tuning]
// Every update allocates and frees the batch's large matrices (the sparse
// input, activations, a 50 x 15600 gradient). With glibc's defaults those
// blocks are mmap'ed and returned to the kernel each time, so the next update
// page-faults them in again: in the profile of docs/performance.md that was
// 14-24% of the run in the kernel. Keep freed memory in the process, as the
// PyTorch / LibTorch speed anchors do with GLIBC_TUNABLES. A user's own
// GLIBC_TUNABLES wins. Results are unaffected: only where memory comes from
// changes, not what is computed.
AllocatorTuning tune_allocator() {
  if (std::getenv("GLIBC_TUNABLES") != nullptr) return AllocatorTuning::KeptUserTunables;
#if defined(__GLIBC__)
  // mallopt returns 1 on success. Setting M_MMAP_THRESHOLD also turns off
  // glibc's dynamic threshold, so the value stays.
  const bool ok = mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024) == 1 && mallopt(M_TRIM_THRESHOLD, INT_MAX) == 1;
  return ok ? AllocatorTuning::Applied : AllocatorTuning::Unsupported;
#else
  return AllocatorTuning::Unsupported;
#endif
}

const char* to_string(AllocatorTuning tuning) {
  switch (tuning) {
    case AllocatorTuning::Applied:
      return "applied";
    case AllocatorTuning::KeptUserTunables:
      return "kept GLIBC_TUNABLES";
    case AllocatorTuning::Unsupported:
      return "unsupported";
  }
  return "unknown";
}

}  // namespace autograd
