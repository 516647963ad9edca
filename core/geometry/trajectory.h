#pragma once

// Camera trajectories of image sequences: the pair motions of consecutive
// frames chained into one pose per frame, world_from_cam as the TUM RGB-D
// benchmark writes them (Sturm et al., IROS 2012).

#include <optional>
#include <string>
#include <vector>

#include "core/geometry/rigid3.h"

namespace regnet {

// Pairs of a sequence are named "<frame0>_<frame1>" (the TUM loader names them
// by their rgb timestamps, loaders/io/tum_dataset.h). Splits `name` at its only
// '_'; false when it holds none or several, or a side is empty.
bool SplitSequencePairName(const std::string& name, std::string* frame0,
                           std::string* frame1);

// The pairs of `pair_names` as one chain of frames: returns the order in which
// pair k runs from frames[k] to frames[k + 1] (frames gets the n + 1 frame
// names, all distinct). nullopt when a name is no sequence pair name or the
// pairs do not form exactly one such chain (a gap, a branch, a frame twice).
std::optional<std::vector<size_t>> SequenceChainOrder(
    const std::vector<std::string>& pair_names,
    std::vector<std::string>* frames);

// Chains the motions of consecutive frames into world_from_cam poses, one per
// frame: pose 0 is world_from_cam0 and pose k + 1 = pose k *
// cam_k_from_cam_k1, where cam_k_from_cam_k1 = next_from_prev[k]^-1 and
// next_from_prev[k] is pair k's cam1_from_cam0 (frame k to frame k + 1).
std::vector<Rigid3d> ChainPairMotions(
    const Rigid3d& world_from_cam0, const std::vector<Rigid3d>& next_from_prev);

}  // namespace regnet
