// Note [tuned at start] (autograd/allocator.cpp), seen from outside: a program
// that uses tensors and never calls autograd::tune_allocator() prints what the
// start-up tuning did and whether a freed 16 MiB block stayed in the heap.
// test/CMakeLists.txt runs it with the environment's ways out set and unset.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "autograd/allocator.h"
#include "autograd/tensor.h"

int main() {
  const autograd::TensorD t = autograd::TensorD::constant(autograd::Matrix<double>::Ones(2, 2));
  std::printf("start-up tuning: %s\n", autograd::to_string(autograd::allocator_tuning_at_start()));
#if defined(__GLIBC__)
  constexpr std::size_t kBytes = 16u << 20;  // above glibc's default mmap threshold, below the tuned one
  const struct mallinfo2 before = mallinfo2();
  void* volatile block = std::malloc(kBytes);
  if (block == nullptr) return 2;
  std::memset(block, 1, kBytes);
  const struct mallinfo2 during = mallinfo2();
  std::printf("a 16 MiB block: %s\n", during.hblks == before.hblks ? "from the heap" : "mmap'ed on its own");
  std::free(block);
#endif
  return t.value()(0, 0) == 1.0 ? 0 : 1;
}
