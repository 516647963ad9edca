// `regnet version [--json]`: the version, the git commit and the versions of
// the libraries the build linked, all captured at configure time.
#include "tools/version_command.h"

#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/util/string_util.h"
#include "tools/command_util.h"
#include "tools/commands.h"

namespace regnet {
namespace {

// "name=version,name=version" (cmake/BuildInfo.cmake) into pairs.
std::vector<std::pair<std::string, std::string>> ParseLibraries(
    const std::string& text) {
  std::vector<std::pair<std::string, std::string>> libraries;
  for (const std::string& item : SplitList(text)) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos) continue;
    const std::string version = item.substr(eq + 1);
    libraries.emplace_back(item.substr(0, eq),
                           version.empty() ? "unknown" : version);
  }
  return libraries;
}

}  // namespace

const BuildInfo& GetBuildInfo() {
  static const BuildInfo info = [] {
    BuildInfo b;
    b.version = REGNET_VERSION;
    b.git_commit = REGNET_GIT_COMMIT;
    b.libraries = ParseLibraries(REGNET_LIBRARY_VERSIONS);
    return b;
  }();
  return info;
}

std::string BuildInfoText(const BuildInfo& info) {
  std::ostringstream text;
  text << "regnet " << info.version << "\n";
  text << "commit " << info.git_commit << "\n";
  text << "libraries (as found at configure time):\n";
  for (const auto& [name, version] : info.libraries) {
    char line[128];
    std::snprintf(line, sizeof(line), "  %-12s %s\n", name.c_str(),
                  version.c_str());
    text << line;
  }
  return text.str();
}

std::string BuildInfoJson(const BuildInfo& info) {
  nlohmann::ordered_json libraries = nlohmann::ordered_json::object();
  for (const auto& [name, version] : info.libraries) libraries[name] = version;
  const nlohmann::ordered_json j = {{"version", info.version},
                                    {"git_commit", info.git_commit},
                                    {"libraries", libraries}};
  return j.dump(2) + "\n";
}

int RunVersion(int argc, char** argv) {
  CLI::App app(
      "Print the version, the git commit the build was configured from "
      "(\"unknown\" outside git) and the versions of the libraries it links "
      "(LibTorch, OpenCV, VTK, HDF5, OpenImageIO, Open3D, Eigen) as CMake "
      "found them.",
      "regnet version");
  bool json = false;
  app.add_flag("--json", json, "print a JSON object instead of text");
  return RunCommand(app, argc, argv, [&]() {
    const BuildInfo& info = GetBuildInfo();
    const std::string text = json ? BuildInfoJson(info) : BuildInfoText(info);
    std::fputs(text.c_str(), stdout);
    return 0;
  });
}

}  // namespace regnet
