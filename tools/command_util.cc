#include "tools/command_util.h"

#include <cstdio>
#include <exception>

#include "core/util/check.h"

namespace regnet {

int RunCommand(CLI::App& app, int argc, char** argv,
               const std::function<int()>& body) {
  try {
    // argv[0] is the subcommand's name.
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", app.get_name().c_str(), e.what());
    return 1;
  }
}

void ParseSize(const std::string& text, int* width, int* height) {
  const size_t x = text.find('x');
  bool ok = x != std::string::npos && x > 0 && x + 1 < text.size();
  if (ok) {
    try {
      size_t used = 0;
      *width = std::stoi(text.substr(0, x), &used);
      ok = used == x;
      const std::string h = text.substr(x + 1);
      *height = std::stoi(h, &used);
      ok = ok && used == h.size() && *width > 0 && *height > 0;
    } catch (const std::exception&) {
      ok = false;
    }
  }
  REGNET_CHECK(ok)
      << "--size must be WxH with positive integers, e.g. 320x240, "
      << "got '" << text << "'";
}

Shard ParseShard(const std::string& text) {
  Shard shard;
  const size_t slash = text.find('/');
  try {
    REGNET_CHECK(slash != std::string::npos) << "";
    size_t used = 0;
    shard.index = std::stoi(text.substr(0, slash), &used);
    REGNET_CHECK(used == slash) << "";
    const std::string count = text.substr(slash + 1);
    shard.count = std::stoi(count, &used);
    REGNET_CHECK(used == count.size()) << "";
  } catch (const std::exception&) {
    REGNET_THROW() << "--shard must be k/n with 1 <= k <= n, got '" << text
                   << "'";
  }
  REGNET_CHECK(shard.count >= 1 && shard.index >= 1 &&
               shard.index <= shard.count)
      << "--shard must be k/n with 1 <= k <= n, got '" << text << "'";
  return shard;
}

}  // namespace regnet
