// autograd::tune_allocator: it must honour GLIBC_TUNABLES (the way out), and
// once applied a large block must come from the heap, not its own mmap, and
// stay in the process after free.

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "autograd/allocator.h"

namespace {

namespace ag = autograd;

// Sanitizers replace malloc; their mallopt does nothing and says so.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitizedMalloc = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
constexpr bool kSanitizedMalloc = true;
#else
constexpr bool kSanitizedMalloc = false;
#endif
#else
constexpr bool kSanitizedMalloc = false;
#endif

/// Sets GLIBC_TUNABLES for its scope and restores the previous state.
class ScopedTunables {
 public:
  explicit ScopedTunables(const char* value) {
    if (const char* old = std::getenv("GLIBC_TUNABLES")) saved_ = old;
    if (value != nullptr) {
      setenv("GLIBC_TUNABLES", value, 1);
    } else {
      unsetenv("GLIBC_TUNABLES");
    }
  }
  ~ScopedTunables() {
    if (saved_) {
      setenv("GLIBC_TUNABLES", saved_->c_str(), 1);
    } else {
      unsetenv("GLIBC_TUNABLES");
    }
  }
  ScopedTunables(const ScopedTunables&) = delete;
  ScopedTunables& operator=(const ScopedTunables&) = delete;

 private:
  std::optional<std::string> saved_;
};

TEST(Allocator, GlibcTunablesIsTheWayOut) {
  const ScopedTunables tunables("glibc.malloc.trim_threshold=131072");
  EXPECT_EQ(ag::tune_allocator(), ag::AllocatorTuning::KeptUserTunables);
  EXPECT_STREQ(ag::to_string(ag::AllocatorTuning::KeptUserTunables), "kept GLIBC_TUNABLES");
}

TEST(Allocator, LargeBlocksComeFromTheHeapAndStayAfterFree) {
  const ScopedTunables tunables(nullptr);
  const ag::AllocatorTuning tuning = ag::tune_allocator();
#if !defined(__GLIBC__)
  EXPECT_EQ(tuning, ag::AllocatorTuning::Unsupported);
  GTEST_SKIP() << "not glibc: tune_allocator does nothing";
#else
  if (kSanitizedMalloc) {
    EXPECT_EQ(tuning, ag::AllocatorTuning::Unsupported);
    GTEST_SKIP() << "a sanitizer's malloc ignores mallopt";
  }
  ASSERT_EQ(tuning, ag::AllocatorTuning::Applied);
  EXPECT_STREQ(ag::to_string(tuning), "applied");
  // 16 MiB: far above glibc's default mmap threshold (128 KiB), below ours
  // (32 MiB). volatile keeps the compiler from eliding the malloc/free pair.
  constexpr std::size_t kBytes = 16u << 20;
  const struct mallinfo2 before = mallinfo2();
  void* volatile block = std::malloc(kBytes);
  ASSERT_NE(block, nullptr);
  std::memset(block, 1, kBytes);
  const struct mallinfo2 during = mallinfo2();
  EXPECT_EQ(during.hblks, before.hblks) << "the block was mmap'ed on its own";
  EXPECT_EQ(during.hblkhd, before.hblkhd);
  EXPECT_GE(during.arena, kBytes);
  std::free(block);
  const struct mallinfo2 after = mallinfo2();
  // Not trimmed: the heap keeps the freed block for the next allocation.
  EXPECT_GE(after.arena, kBytes);
  EXPECT_GE(after.fordblks, kBytes);
#endif
}

}  // namespace
