#pragma once

// The learned registration methods of docs/PROTOCOL.md section 4 (torch-free
// header):
// - regnet: learned features + the JPN's Jacobian at level 0, numerical at
//   levels 1-3 (needs a model trained with the JPN);
// - regnet-nj: the same model's features with the numerical Jacobian at every
//   level (needs a JPN model: it is RegNet's ablation);
// - learned-feature: a model trained with the numerical Jacobian (no JPN),
//   numerical Jacobian at test time.
// All run the model's pipeline (core/regnet_model_torch.h): pairs resized to
// the model's input size, four levels, MethodOptions::iterations_per_level LM
// iterations per level with the fixed damping the model was trained with. RGB-D
// mode warps with v0's depth; monocular mode with the depth-basis network's
// depth, its weights refined jointly with the pose at the finest level.

#include <memory>
#include <string>

#include "core/methods/registration_method.h"

namespace regnet {

// Part of libregnet_learned.so: code outside it creates these methods through
// CreateRegistrationMethod (or LearnedLibrary::CreateMethod,
// core/methods/learned_library.h), which checks `options` first. Throws
// regnet::Error when the model file is missing, unreadable, or of the wrong
// kind for `name` (a JPN model for learned-feature, a non-JPN model for
// regnet / regnet-nj). Prints the model's ModelInfo::Brief() (with its hash) to
// stderr unless options say otherwise.
std::unique_ptr<RegistrationMethod> CreateLearnedMethod(
    const std::string& name, const MethodOptions& options);

// True for "regnet", "regnet-nj" and "learned-feature".
inline bool IsLearnedMethodName(const std::string& name) {
  return name == "regnet" || name == "regnet-nj" || name == "learned-feature";
}

}  // namespace regnet
