#pragma once

#include <string>
#include <vector>

namespace regnet {

// The items of a `separator`-separated list, empty items dropped: "a,,b," gives
// {"a", "b"} and "" gives {}. For command-line lists such as --methods a,b.
std::vector<std::string> SplitList(const std::string& text,
                                   char separator = ',');

// The standard base64 encoding (RFC 4648, with '=' padding) of `bytes`, e.g.
// for data: URIs.
std::string Base64Encode(const std::string& bytes);

// `text` with &, <, >, " and ' replaced by their HTML character references, so
// it can stand in HTML text and attribute values.
std::string EscapeHtml(const std::string& text);

}  // namespace regnet
