#include "tools/command_util.h"

#include <cstdio>
#include <exception>

#include "core/check.h"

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
    REGNET_THROW() << "--shard must be k/n with 1 <= k <= n, got '" << text << "'";
  }
  REGNET_CHECK(shard.count >= 1 && shard.index >= 1 && shard.index <= shard.count)
      << "--shard must be k/n with 1 <= k <= n, got '" << text << "'";
  return shard;
}

}  // namespace regnet
