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

// RFC 4648 section 10's test vectors.
TEST(Base64Encode, MatchesTheRfcTestVectors) {
  EXPECT_EQ(Base64Encode(""), "");
  EXPECT_EQ(Base64Encode("f"), "Zg==");
  EXPECT_EQ(Base64Encode("fo"), "Zm8=");
  EXPECT_EQ(Base64Encode("foo"), "Zm9v");
  EXPECT_EQ(Base64Encode("foob"), "Zm9vYg==");
  EXPECT_EQ(Base64Encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(Base64Encode("foobar"), "Zm9vYmFy");
}

TEST(Base64Encode, EncodesHighAndNulBytes) {
  EXPECT_EQ(Base64Encode(std::string("\x89PNG\0", 5)), "iVBORwA=");
  EXPECT_EQ(Base64Encode("\xff\xfe\xfd"), "//79");
}

TEST(EscapeHtml, ReplacesTheMarkupCharacters) {
  EXPECT_EQ(EscapeHtml("a < b && c > \"d\" 'e'"),
            "a &lt; b &amp;&amp; c &gt; &quot;d&quot; &#39;e&#39;");
  EXPECT_EQ(EscapeHtml("</table><script>"), "&lt;/table&gt;&lt;script&gt;");
  EXPECT_EQ(EscapeHtml("plain"), "plain");
}

}  // namespace
}  // namespace regnet
