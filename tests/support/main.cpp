#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

#include "support/property.hpp"

namespace armlab::testing {
namespace {
std::optional<std::uint64_t> g_count;
std::optional<std::uint64_t> g_seed;
}  // namespace

std::uint64_t property_count(std::uint64_t fallback) {
  return g_count.value_or(fallback);
}
std::uint64_t property_seed(std::uint64_t fallback) {
  return g_seed.value_or(fallback);
}
std::string source_path(const std::string& relative) {
  return std::string(ARMLAB_SOURCE_DIR) + "/" + relative;
}

}  // namespace armlab::testing

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--count=", 8) == 0)
      armlab::testing::g_count = std::strtoull(argv[i] + 8, nullptr, 10);
    if (std::strncmp(argv[i], "--seed=", 7) == 0)
      armlab::testing::g_seed = std::strtoull(argv[i] + 7, nullptr, 10);
  }
  return RUN_ALL_TESTS();
}
