#include "autograd/allocator.h"

#include <climits>
#include <cstdlib>
#include <string_view>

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

// Note [tuned at start]
// Speed must not depend on a call a user can miss (without it a 2-512-2 MLP's
// training step took about twice the CPU time: docs/performance.md,
// "Allocator tuning without a call"). So the tuning runs when a program that
// uses the autograd starts: a namespace-scope object of autograd/tensor.cpp
// (the translation unit every tensor user links, so a static library keeps
// it) calls tune_at_start() during static initialisation, before main() and
// its threads. The ways out are the environment's: GLIBC_TUNABLES (the
// user's own malloc settings) or MSP_MALLOC=default (glibc's defaults). The
// Python module sets MSP_MALLOC=default while it loads (python/msp/__init__.py),
// so importing msp leaves the interpreter's malloc alone; msp.train tunes
// explicitly, as the command line does.
AllocatorTuning detail::tune_at_start() {
  if (const char* v = std::getenv("MSP_MALLOC"); v != nullptr && std::string_view(v) == "default") {
    return AllocatorTuning::Declined;
  }
  return tune_allocator();
}

const char* to_string(AllocatorTuning tuning) {
  switch (tuning) {
    case AllocatorTuning::Applied:
      return "applied";
    case AllocatorTuning::KeptUserTunables:
      return "kept GLIBC_TUNABLES";
    case AllocatorTuning::Unsupported:
      return "unsupported";
    case AllocatorTuning::Declined:
      return "declined (MSP_MALLOC=default)";
  }
  return "unknown";
}

}  // namespace autograd
