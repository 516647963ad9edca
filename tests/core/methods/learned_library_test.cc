// The learned methods through libregnet_learned.so, opened on demand: the
// classical methods never load LibTorch, a learned one (alone and as a stage
// of a composition) loads it and registers, a missing library is named.
#include "core/methods/learned_library.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/methods/registration_method.h"
#include "core/util/check.h"
#include "core/util/dynamic_library.h"
#include "tests/core/engine_test_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

constexpr const char kLibTorch[] = "libtorch_cpu";

// The plane pair at the tiny network's input size (128 x 96).
ImagePair Pair() { return test::PlanePair(128, 96); }

// A tiny model trained for one batch on the plane pair (with a JPN), once.
const std::string& TinyModel() {
  static const std::string path = [] {
    const std::string out = test::MakeTempDir("learned_library") + "/m.pt";
    TrainOptions o;
    o.config = "tiny";
    o.stage_steps = {1, 0, 0, 0};
    o.batch_size = 2;
    o.val_fraction = 0;
    o.checkpoint_every = 0;
    o.quiet = true;
    GetLearnedLibrary().Train(VectorPairSource({Pair(), Pair()}), o, out);
    return out;
  }();
  return path;
}

// Death tests re-run the test binary, so that each statement below starts in a
// process that has loaded nothing yet.
class LearnedLibraryTest : public ::testing::Test {
 protected:
  void SetUp() override { GTEST_FLAG_SET(death_test_style, "threadsafe"); }
};

// Registers the plane pair with `method` and exits 0 when LibTorch is not
// mapped afterwards, 1 when it is.
[[noreturn]] void RegisterAndExitWithLibTorchState(const std::string& method) {
  MethodOptions options;
  const ImagePair pair = Pair();
  const RegistrationResult r = CreateRegistrationMethod(method, options)
                                   ->Register(pair, Rigid3d::Identity());
  std::fprintf(stderr, "%s: %s\n", method.c_str(),
               TerminationTypeName(r.summary.termination));
  std::exit(IsLibraryLoaded(kLibTorch) ? 1 : 0);
}

TEST_F(LearnedLibraryTest, ClassicalMethodsNeverLoadLibTorch) {
  for (const char* method :
       {"conventional", "sift-pnp", "opencv-rgbd", "sift-pnp+conventional"}) {
    EXPECT_EXIT(RegisterAndExitWithLibTorchState(method),
                ::testing::ExitedWithCode(0), "")
        << method << " loaded LibTorch";
  }
}

TEST_F(LearnedLibraryTest, LearnedMethodLoadsLibTorchOnDemandAndRegisters) {
  MethodOptions options;
  options.model_path = TinyModel();
  EXPECT_TRUE(IsLibraryLoaded(kLibTorch));
  EXPECT_TRUE(IsLibraryLoaded("libregnet_learned"));
  const ImagePair pair = Pair();
  auto regnet = CreateRegistrationMethod("regnet", options);
  EXPECT_EQ(regnet->Name(), "regnet");
  const RegistrationResult r = regnet->Register(pair, Rigid3d::Identity());
  EXPECT_NE(r.summary.termination, TerminationType::kFailure)
      << r.summary.message;
  EXPECT_GT(r.summary.num_iterations, 0);
  EXPECT_EQ(r.depth0.width(), pair.v0.depth.width());  // RGB-D: D0 kept
  EXPECT_TRUE(r.initial_depth0.empty());               // no depth refined

  // Mono: the refined depth and the network's depth it started from, both at
  // v0's stored size.
  MethodOptions mono = options;
  mono.mode = DepthMode::kMono;
  ImagePair without_depth = pair;
  without_depth.v0.depth = ImageF();
  const RegistrationResult m = CreateRegistrationMethod("regnet", mono)
                                   ->Register(without_depth, Rigid3d());
  EXPECT_EQ(m.depth0.width(), pair.v0.image.width());
  EXPECT_EQ(m.depth0.height(), pair.v0.image.height());
  EXPECT_EQ(m.initial_depth0.width(), pair.v0.image.width());
  EXPECT_EQ(m.initial_depth0.height(), pair.v0.image.height());

  // A learned stage of a composition runs from the classical stage's pose.
  const RegistrationResult c =
      CreateRegistrationMethod("conventional+regnet", options)
          ->Register(pair, Rigid3d::Identity());
  ASSERT_EQ(c.stages.size(), 2u);
  EXPECT_EQ(c.stages[1].method, "regnet");
  EXPECT_EQ(c.stages[1].start, "conventional");
  EXPECT_NE(c.stages[1].summary.termination, TerminationType::kFailure)
      << c.stages[1].summary.message;

  // The model file's own description, read through the library.
  const ModelInfo info = GetLearnedLibrary().ReadModelInfo(TinyModel());
  EXPECT_EQ(info.config.name, "tiny");
  EXPECT_FALSE(info.hash.empty());
}

TEST_F(LearnedLibraryTest, MissingLibraryIsNamedAndClassicalMethodsStillRun) {
  const std::string path = "/nonexistent/libregnet_learned.so";
  try {
    OpenLearnedLibrary(path);
    ADD_FAILURE() << "opened " << path;
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("cannot open shared object file"), std::string::npos)
        << what;
    EXPECT_NE(what.find(kLearnedLibraryEnv), std::string::npos) << what;
  }
  // The same through CreateRegistrationMethod, in a fresh process whose
  // REGNET_LEARNED_LIBRARY points nowhere; conventional is unaffected.
  auto run = [&](const std::string& method) {
    setenv(kLearnedLibraryEnv, path.c_str(), 1);
    MethodOptions options;
    options.model_path = "unused.pt";
    try {
      CreateRegistrationMethod(method, options);
    } catch (const Error& e) {
      std::fprintf(stderr, "%s\n", e.what());
      std::exit(3);
    }
    std::exit(0);
  };
  EXPECT_EXIT(run("regnet"), ::testing::ExitedWithCode(3),
              "cannot load /nonexistent/libregnet_learned.so");
  EXPECT_EXIT(run("conventional"), ::testing::ExitedWithCode(0), "");
}

TEST_F(LearnedLibraryTest, LibraryOfAnotherKindIsRefused) {
  try {
    OpenLearnedLibrary("libm.so.6");
    ADD_FAILURE() << "libm.so.6 accepted as the learned library";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("has no symbol RegnetLearnedLibrary"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace regnet
