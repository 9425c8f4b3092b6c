// wcs::Fnv1a64 against the published FNV-1a 64-bit test vectors (Landon Curt Noll's FNV test
// suite, http://www.isthe.com/chongo/tech/comp/fnv/).

#include "wcs/common/hash.h"

#include <string>

#include <gtest/gtest.h>

namespace wcs {
namespace {

TEST(Fnv1a64, MatchesThePublishedTestVectors) {
  EXPECT_EQ(Fnv1a64Hex(""), "cbf29ce484222325");
  EXPECT_EQ(Fnv1a64Hex("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(Fnv1a64Hex("b"), "af63df4c8601f1a5");
  EXPECT_EQ(Fnv1a64Hex("foobar"), "85944171f73967e8");
  EXPECT_EQ(Fnv1a64("a"), 0xaf63dc4c8601ec8cULL);
}

TEST(Fnv1a64, HashesEveryByteIncludingZeroAndHighBytes) {
  const std::string with_zero("a\0b", 3);
  EXPECT_NE(Fnv1a64(with_zero), Fnv1a64("ab"));
  // By the definition, one byte b from basis h: (h xor b) * prime.
  const unsigned char high = 0xff;
  EXPECT_EQ(Fnv1a64(std::string(1, static_cast<char>(high))), (kFnv1a64Basis ^ high) * 0x100000001b3ULL);
}

TEST(Fnv1a64, StartsFromTheGivenBasis) {
  EXPECT_EQ(Fnv1a64("", 12345), 12345u);
  EXPECT_EQ(Fnv1a64Hex("", 1), "0000000000000001");  // always 16 digits
  EXPECT_EQ(Fnv1a64("a", 7), (7ULL ^ 'a') * 0x100000001b3ULL);
}

}  // namespace
}  // namespace wcs
