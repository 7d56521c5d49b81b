#include "lasercam/result.hpp"

#include <gtest/gtest.h>

namespace lasercam {
namespace {

Result<int> parse_positive(int v) {
  if (v <= 0) return fail("value ", std::to_string(v), " is not positive");
  return v;
}

TEST(Result, CarriesValueOrError) {
  EXPECT_EQ(parse_positive(3).value(), 3);
  auto bad = parse_positive(-2);
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().message, "value -2 is not positive");
  EXPECT_EQ(bad.error().context("sick.baud").message, "sick.baud: value -2 is not positive");
}

}  // namespace
}  // namespace lasercam
