// The entry point of libregnet_learned.so: its LearnedLibrary
// (core/methods/learned_library.h), backed by the LibTorch code of core/nn and
// the learned methods.
#include "core/methods/learned_library.h"
#include "core/methods/learned_methods.h"

namespace regnet {
namespace {

class TorchLearnedLibrary : public LearnedLibrary {
 public:
  std::unique_ptr<RegistrationMethod> CreateMethod(
      const std::string& name, const MethodOptions& options) const override {
    return CreateLearnedMethod(name, options);
  }
  std::unique_ptr<ModelProblem> CreateModelProblem(
      const std::string& model_path, const ImagePair& pair,
      const ModelProblemOptions& options) const override {
    return std::make_unique<ModelProblem>(model_path, pair, options);
  }
  TrainSummary Train(const PairSource& data, const TrainOptions& options,
                     const std::string& out_path) const override {
    return regnet::Train(data, options, out_path);
  }
  ModelInfo ReadModelInfo(const std::string& path) const override {
    return regnet::ReadModelInfo(path);
  }
};

}  // namespace
}  // namespace regnet

extern "C" __attribute__((visibility("default"))) const regnet::LearnedLibrary*
RegnetLearnedLibrary(int abi_version) {
  static const regnet::TorchLearnedLibrary library;
  return abi_version == regnet::kLearnedLibraryAbiVersion ? &library : nullptr;
}
