// Whether this test executable is a sanitizer build (cmake/Sanitizers.cmake: build-asan, build-race,
// build-fuzz). Tests of the plain build's resources skip there: the memory-estimate tests compare the
// estimate with the peak RSS of a run, and ASan's and TSan's shadow memory and allocator redzones
// multiply that RSS (2-8x), so they measure the sanitizer, not the estimate (docs/DEVELOPING.md).
#pragma once

namespace sphfem_test {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr bool kSanitizedBuild = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
inline constexpr bool kSanitizedBuild = true;
#else
inline constexpr bool kSanitizedBuild = false;
#endif
#else
inline constexpr bool kSanitizedBuild = false;
#endif

}  // namespace sphfem_test

/// Skips a test that measures the peak RSS of a run in a sanitizer build (see above).
#define SPHFEM_SKIP_RSS_UNDER_SANITIZER()                                                                  \
  do {                                                                                                     \
    if (sphfem_test::kSanitizedBuild)                                                                      \
      GTEST_SKIP() << "sanitizer build: peak RSS includes the sanitizer's shadow memory (cmake/Sanitizers.cmake)"; \
  } while (0)
