#include "core/geometry/trajectory.h"

#include <map>
#include <set>

namespace regnet {

bool SplitSequencePairName(const std::string& name, std::string* frame0,
                           std::string* frame1) {
  const size_t sep = name.find('_');
  if (sep == std::string::npos || sep == 0 || sep + 1 == name.size() ||
      name.find('_', sep + 1) != std::string::npos) {
    return false;
  }
  *frame0 = name.substr(0, sep);
  *frame1 = name.substr(sep + 1);
  return true;
}

std::optional<std::vector<size_t>> SequenceChainOrder(
    const std::vector<std::string>& pair_names,
    std::vector<std::string>* frames) {
  if (pair_names.empty()) return std::nullopt;
  // The pair leaving each frame, and the frames some pair arrives at.
  std::map<std::string, size_t> leaving;
  std::set<std::string> arriving;
  for (size_t i = 0; i < pair_names.size(); ++i) {
    std::string f0, f1;
    if (!SplitSequencePairName(pair_names[i], &f0, &f1) || f0 == f1) {
      return std::nullopt;
    }
    if (!leaving.emplace(f0, i).second || !arriving.insert(f1).second) {
      return std::nullopt;  // a branch
    }
  }
  // The chain starts at the one frame no pair arrives at.
  std::string start;
  for (const auto& [frame, index] : leaving) {
    if (arriving.count(frame)) continue;
    if (!start.empty()) return std::nullopt;  // two chains
    start = frame;
  }
  if (start.empty()) return std::nullopt;  // a cycle
  std::vector<size_t> order;
  std::vector<std::string> chain = {start};
  for (auto it = leaving.find(start); it != leaving.end();
       it = leaving.find(chain.back())) {
    order.push_back(it->second);
    std::string f0, f1;
    SplitSequencePairName(pair_names[it->second], &f0, &f1);
    chain.push_back(f1);
  }
  if (order.size() != pair_names.size()) return std::nullopt;
  if (frames) *frames = std::move(chain);
  return order;
}

std::vector<Rigid3d> ChainPairMotions(
    const Rigid3d& world_from_cam0,
    const std::vector<Rigid3d>& next_from_prev) {
  std::vector<Rigid3d> world_from_cam = {world_from_cam0};
  for (const Rigid3d& cam_next_from_cam_prev : next_from_prev) {
    world_from_cam.push_back(world_from_cam.back() *
                             cam_next_from_cam_prev.Inverse());
  }
  return world_from_cam;
}

}  // namespace regnet
