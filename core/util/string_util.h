#pragma once

#include <string>
#include <vector>

namespace regnet {

// The items of a `separator`-separated list, empty items dropped: "a,,b," gives
// {"a", "b"} and "" gives {}. For command-line lists such as --methods a,b.
std::vector<std::string> SplitList(const std::string& text,
                                   char separator = ',');

}  // namespace regnet
