#pragma once
/// Allocator tuning for small, allocation-heavy models.
///
/// Every forward and backward allocates and frees its matrices. With glibc's
/// defaults a freed block above 128 KiB goes back to the kernel (munmap, or a
/// heap trim), so the next step page-faults it in again: a small double MLP
/// then spends most of its time in page faults, and msp's own updates spent
/// 14-24% of their time in the kernel (docs/performance.md). tune_allocator()
/// keeps freed memory in the process instead. It changes where memory comes
/// from, never what is computed.
///
/// Since 0.2 a program that links the autograd library gets this without a
/// call: it is applied when the program starts (Note [tuned at start] in
/// autograd/allocator.cpp), unless GLIBC_TUNABLES is set or MSP_MALLOC=default
/// is (both ways out). Calling tune_allocator() yourself stays harmless.

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

namespace autograd {

/// What tune_allocator() did.
enum class AllocatorTuning {
  Applied,           ///< the thresholds below are now in force
  KeptUserTunables,  ///< GLIBC_TUNABLES is set: the user's own malloc settings win, nothing changed
  Unsupported,       ///< not glibc (or mallopt refused): nothing changed
  Declined,          ///< start-up tuning only: MSP_MALLOC=default asked for glibc's own defaults
};

/// Keeps freed memory in the process for the rest of its life: blocks up to
/// 32 MiB come from the heap instead of their own mmap, and the heap is never
/// trimmed (glibc mallopt: M_MMAP_THRESHOLD = 32 MiB, M_TRIM_THRESHOLD =
/// INT_MAX). Process-wide; call it once, early in main(), before the threads
/// start. Does nothing when the GLIBC_TUNABLES environment variable is set
/// (that is the way out: e.g. GLIBC_TUNABLES=glibc.malloc.trim_threshold=131072
/// restores the default trimming) and on a C library other than glibc.
/// The `msp` command line calls it first thing. The cost: a process keeps
/// its peak heap until it exits.
AllocatorTuning tune_allocator();

namespace detail {
/// The start-up tuning (Note [tuned at start]): tune_allocator() unless
/// MSP_MALLOC=default. Called once, by autograd/tensor.cpp.
AllocatorTuning tune_at_start();
}  // namespace detail

/// What the start-up tuning did in this process (Note [tuned at start]):
/// Applied, KeptUserTunables, Unsupported, or Declined when MSP_MALLOC was
/// "default" at start-up.
AllocatorTuning allocator_tuning_at_start();

/// A readable name of the outcome ("applied", "kept GLIBC_TUNABLES", "unsupported").
const char* to_string(AllocatorTuning tuning);

}  // namespace autograd
