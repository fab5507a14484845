#pragma once
// Whether this test binary is a sanitizer build's (armlab_test defines ARMLAB_SANITIZED when
// ARMLAB_SANITIZE is on), and the pace a realtime test asks for there. ASan runs the code about
// three times slower, TSan five to fifteen times, so a test that holds a 200 Hz loop and 10 Hz
// frames in a normal build asks for less under a sanitizer; what it asserts is the same. The
// normal build always takes the first value (docs/sanitizers.md).

namespace armlab::testing {

#ifdef ARMLAB_SANITIZED
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif

// `normal` in a normal build, `sanitized` in a sanitizer build.
template <class T>
constexpr T unless_sanitized(T normal, T sanitized) {
  return kSanitized ? sanitized : normal;
}

}  // namespace armlab::testing
