#include "core/util/string_util.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace regnet {
namespace {

using Items = std::vector<std::string>;

TEST(SplitList, SplitsAtTheSeparatorAndDropsEmptyItems) {
  EXPECT_EQ(SplitList("a,b,c"), (Items{"a", "b", "c"}));
  EXPECT_EQ(SplitList(",a,,b,"), (Items{"a", "b"}));
  EXPECT_EQ(SplitList("one"), (Items{"one"}));
  EXPECT_EQ(SplitList(""), Items{});
  EXPECT_EQ(SplitList(",,,"), Items{});
}

TEST(SplitList, KeepsSpacesAndOtherSeparators) {
  EXPECT_EQ(SplitList(" a , b"), (Items{" a ", " b"}));
  EXPECT_EQ(SplitList("10:20,30:40", ':'), (Items{"10", "20,30", "40"}));
}

}  // namespace
}  // namespace regnet
