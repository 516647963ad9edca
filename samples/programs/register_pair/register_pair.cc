// register_pair: registers one pair of a DeMoN HDF5 file with one of the
// suite's methods, from the identity pose, and prints the estimated motion
// cam1_from_cam0 with its errors against the file's ground truth (DeMoN's
// rotation and translation-direction errors, docs/PROTOCOL.md 1, and the
// reprojection error, docs/PROTOCOL.md 3).
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "core/eval/metrics.h"
#include "core/methods/learned_library.h"
#include "core/methods/registration_method.h"
#include "core/util/check.h"
#include "loaders/io/dataset.h"

namespace {

struct Arguments {
  std::string data;
  std::string pair;  // "" = the file's first pair
  std::string method = "conventional";
  std::string model;
  int threads = 1;
};

void PrintUsage(std::FILE* out) {
  std::fprintf(out,
               "usage: register_pair DATA.h5 [--pair NAME] [--method NAME]\n"
               "                     [--model FILE] [--threads N]\n\n"
               "Registers one pair of a DeMoN HDF5 file from the identity\n"
               "pose and prints the pose and its errors against the ground\n"
               "truth.\n\n"
               "  --pair NAME    the pair (default: the file's first)\n"
               "  --method NAME  the method (default conventional), one of\n"
               "                ");
  for (const std::string& name : regnet::RegistrationMethodNames())
    std::fprintf(out, " %s", name.c_str());
  std::fprintf(out,
               ",\n"
               "                 or A+B: A, then B from A's pose\n"
               "  --model FILE   model file of the learned methods (regnet,\n"
               "                 regnet-nj, learned-feature)\n"
               "  --threads N    CPU threads of the method (default 1)\n");
}

// The integer `text` of option `flag`; throws unless it is an integer in
// [lo, hi].
int ParseInt(const std::string& text, const char* flag, int lo, int hi) {
  char* end = nullptr;
  errno = 0;
  const long value = std::strtol(text.c_str(), &end, 10);
  REGNET_CHECK(!text.empty() && *end == '\0' && errno == 0 && value >= lo &&
               value <= hi)
      << flag << " must be an integer from " << lo << " to " << hi << ", not '"
      << text << "'";
  return static_cast<int>(value);
}

// Fills `args` from the command line; false when --help was asked for.
bool ParseArguments(int argc, char** argv, Arguments* args) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") return false;
    if (arg.rfind("--", 0) != 0) {
      REGNET_CHECK(args->data.empty()) << "unexpected argument '" << arg << "'";
      args->data = arg;
      continue;
    }
    REGNET_CHECK(i + 1 < argc) << arg << " needs a value";
    const std::string value = argv[++i];
    if (arg == "--pair") {
      args->pair = value;
    } else if (arg == "--method") {
      args->method = value;
    } else if (arg == "--model") {
      args->model = value;
    } else if (arg == "--threads") {
      args->threads = ParseInt(value, "--threads", 1, 1024);
    } else {
      REGNET_THROW() << "unknown option " << arg << " (see --help)";
    }
  }
  REGNET_CHECK(!args->data.empty()) << "no DATA.h5 given (see --help)";
  return true;
}

void PrintResult(const regnet::ImagePair& pair,
                 const regnet::RegistrationResult& result) {
  const regnet::Rigid3d& pose = result.cam1_from_cam0;
  std::printf("%s\n", result.summary.BriefReport().c_str());
  std::printf("verdict: %s\n", result.verdict.trusted
                                   ? "trusted"
                                   : result.verdict.reason.c_str());
  std::printf("cam1_from_cam0:\n");
  for (int r = 0; r < 3; ++r) {
    std::printf("  [% .6f % .6f % .6f | % .6f]\n", pose.rotation(r, 0),
                pose.rotation(r, 1), pose.rotation(r, 2), pose.translation[r]);
  }
  const regnet::MotionErrors errors =
      regnet::ComputeMotionErrors(pair.cam1_from_cam0(), pose);
  std::printf("rotation error: %.3f deg\n", errors.rotation_deg);
  std::printf("translation direction error: %.3f deg\n",
              errors.translation_deg);
  // The depth the method used, where it is at v0's stored size; else D0.
  const regnet::ImageF& depth0 =
      result.depth0.width() == pair.v0.image.width() &&
              result.depth0.height() == pair.v0.image.height()
          ? result.depth0
          : regnet::ImageF();
  std::printf("reprojection error: %.3f %% of the width\n",
              regnet::ReprojectionErrorPercent(pair, pose, depth0));
}

}  // namespace

int main(int argc, char** argv) {
  try {
    Arguments args;
    if (!ParseArguments(argc, argv, &args)) {
      PrintUsage(stdout);
      return 0;
    }
#ifdef REGNET_LEARNED_LIBRARY_PATH
    // The learned methods are opened from libregnet_learned.so, looked for
    // beside the running executable or from $REGNET_LEARNED_LIBRARY: point
    // the variable at the installed library unless it is already set.
    setenv(regnet::kLearnedLibraryEnv, REGNET_LEARNED_LIBRARY_PATH, 0);
#endif
    const auto dataset = regnet::OpenDataset(args.data);
    REGNET_CHECK(dataset->NumPairs() > 0) << args.data << " holds no pairs";
    const regnet::ImagePair pair =
        dataset->ReadPair(args.pair.empty() ? 0 : dataset->IndexOf(args.pair));

    regnet::MethodOptions options;
    options.model_path = args.model;
    options.num_threads = args.threads;
    const auto method = regnet::CreateRegistrationMethod(args.method, options);
    std::printf("pair %s (%dx%d), method %s\n", pair.name.c_str(),
                pair.v0.image.width(), pair.v0.image.height(),
                method->Name().c_str());
    PrintResult(pair, method->Register(pair, regnet::Rigid3d::Identity()));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "register_pair: error: %s\n", e.what());
    return 1;
  }
}
