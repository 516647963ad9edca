#pragma once

#include <string>
#include <utility>
#include <vector>

namespace regnet {

// What the build is: fixed at configure time (cmake/BuildInfo.cmake), so
// reading it loads no library, LibTorch included.
struct BuildInfo {
  // The project version (CMake's project(VERSION)).
  std::string version;
  // The source tree's git commit (12 hex digits), "unknown" outside git.
  std::string git_commit;
  // (library, version) as CMake found them: LibTorch, OpenCV, VTK, HDF5,
  // OpenImageIO, Open3D, Eigen, in that order; "unknown" where the package
  // reported no version.
  std::vector<std::pair<std::string, std::string>> libraries;
};

const BuildInfo& GetBuildInfo();

// `regnet version` as text: "regnet <version>", the commit and one line per
// library.
std::string BuildInfoText(const BuildInfo& info);
// `regnet version --json`: {"version", "git_commit", "libraries": {name:
// version}}.
std::string BuildInfoJson(const BuildInfo& info);

}  // namespace regnet
