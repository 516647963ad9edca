#pragma once

// The learned parts of the suite (core/nn's networks and LM solver, the
// learned methods, the model problem, training) are built into one shared
// library, libregnet_learned.so, the only part of the suite that links
// LibTorch. Everything else reaches them through this torch-free interface,
// which opens the library with dlopen on first use: commands and tests that
// run no network never load LibTorch.

#include <memory>
#include <string>

#include "core/geometry/image_pair.h"
#include "core/methods/registration_method.h"
#include "core/nn/model_problem.h"
#include "core/nn/regnet_model.h"
#include "core/nn/trainer.h"

namespace regnet {

// What libregnet_learned.so provides. Objects it creates are destroyed by the
// caller; their code stays loaded until the process exits.
class LearnedLibrary {
 public:
  virtual ~LearnedLibrary() = default;

  // A learned method (core/methods/learned_methods.h), not wrapped with a
  // verdict: CreateRegistrationMethod checks the options and wraps it.
  virtual std::unique_ptr<RegistrationMethod> CreateMethod(
      const std::string& name, const MethodOptions& options) const = 0;
  // The model's feature-metric problem of one pair (core/nn/model_problem.h).
  virtual std::unique_ptr<ModelProblem> CreateModelProblem(
      const std::string& model_path, const ImagePair& pair,
      const ModelProblemOptions& options) const = 0;
  // Trains a model (core/nn/trainer.h).
  virtual TrainSummary Train(const PairSource& data,
                             const TrainOptions& options,
                             const std::string& out_path) const = 0;
  // What a model file says about itself (core/nn/regnet_model.h).
  virtual ModelInfo ReadModelInfo(const std::string& path) const = 0;
};

// The C entry point libregnet_learned.so exports. It returns its
// LearnedLibrary when `abi_version` is the kLearnedLibraryAbiVersion it was
// built with, nullptr otherwise (a library of another build).
#define REGNET_LEARNED_LIBRARY_ENTRY "RegnetLearnedLibrary"
constexpr int kLearnedLibraryAbiVersion = 1;
extern "C" {
using LearnedLibraryEntry = const LearnedLibrary* (*)(int abi_version);
}

// The environment variable that overrides where the library is looked for.
constexpr const char kLearnedLibraryEnv[] = "REGNET_LEARNED_LIBRARY";

// Where GetLearnedLibrary() looks: $REGNET_LEARNED_LIBRARY, else
// libregnet_learned.so beside the running executable (the build tree), else
// in REGNET_LEARNED_LIBRARY_DIR relative to the executable's folder (an
// installed tree; CMake's REGNET_LIBRARY_RELATIVE_DIR, e.g. ../lib/regnet).
std::string LearnedLibraryPath();

// Opens the library at `path` and returns its interface; throws regnet::Error
// naming the path and dlerror() when it is missing, fails to load or is of
// another build.
const LearnedLibrary& OpenLearnedLibrary(const std::string& path);

// OpenLearnedLibrary(LearnedLibraryPath()), opened once per process
// (thread-safe); a failure is thrown again on every call.
const LearnedLibrary& GetLearnedLibrary();

}  // namespace regnet
