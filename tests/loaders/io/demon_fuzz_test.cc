// Fuzz-style robustness: bytes of a valid DeMoN .h5 file (and of its WebP / LZ4
// payloads) are mutated hundreds of times; every read must either succeed with
// a consistent result or throw regnet::Error -- never crash, hang or throw
// anything else. Labelled "fuzz"; scripts/test.sh also runs it under
// AddressSanitizer and UndefinedBehaviorSanitizer.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "core/util/check.h"
#include "loaders/io/demon_codec.h"
#include "loaders/io/demon_h5_dataset.h"
#include "loaders/io/demon_h5_writer.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

Frame SmallFrame(int seed) {
  Frame f;
  f.image = ImageRgb8(16, 12, 3);
  f.depth = ImageF(16, 12, 1);
  for (int y = 0; y < 12; ++y) {
    for (int x = 0; x < 16; ++x) {
      for (int c = 0; c < 3; ++c) {
        f.image.at(x, y, c) =
            static_cast<uint8_t>(x * 13 + y * 7 + c * 50 + seed);
      }
      f.depth.at(x, y) = 1.f + 0.1f * x + 0.05f * y;
    }
  }
  f.camera.fx = f.camera.fy = 20;
  f.camera.cx = 8;
  f.camera.cy = 6;
  return f;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void WriteAll(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), bytes.size());
}

// Reads everything. Exit codes of the probe: 0 read fine and consistent, 1
// clean regnet::Error, 2 an inconsistent result, 3 another exception type.
int ReadEverything(const std::string& path) {
  try {
    auto ds = OpenDemonH5Dataset(path);
    for (size_t i = 0; i < ds->NumPairs(); ++i) {
      const ImagePair p = ds->ReadPair(i);
      // A result that is returned must be consistent.
      for (const Frame* f : {&p.v0, &p.v1}) {
        if (f->image.channels() != 3 || f->depth.width() != f->image.width() ||
            f->depth.height() != f->image.height()) {
          return 2;
        }
        for (size_t k = 0; k < f->depth.size(); ++k) {
          const float d = f->depth.data()[k];
          if (!(std::isfinite(d) && d >= 0.f)) return 2;
        }
      }
    }
    return 0;
  } catch (const Error&) {
    return 1;
  } catch (...) {
    return 3;
  }
}

// Runs ReadEverything in a child process so that a crash or a hang inside the
// HDF5 library is reported (with the iteration) instead of killing the suite.
// Returns the exit code, or 100 + signal for a crash, or 99 for a hang.
int ProbeInChild(const std::string& path) {
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid == 0) _exit(ReadEverything(path));
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(20);
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      return 99;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (WIFSIGNALED(status)) return 100 + WTERMSIG(status);
  return WEXITSTATUS(status);
}

TEST(DemonFuzz, MutatedFilesFailCleanly) {
  const std::string dir = test::MakeTempDir("regnet_fuzz");
  const std::string valid = dir + "/valid.h5";
  {
    WriteOptions options;
    options.lossless = true;
    auto w = CreateDemonH5Writer(valid, options);
    for (int i = 0; i < 2; ++i) {
      ImagePair p;
      p.name = "pair" + std::to_string(i);
      p.v0 = SmallFrame(i);
      p.v1 = SmallFrame(i + 5);
      w->Write(p);
    }
    w->Commit();
  }
  ASSERT_EQ(ReadEverything(valid), 0);
  const std::string original = ReadAll(valid);
  ASSERT_GT(original.size(), 1000u);

  std::mt19937 rng(12345);
  const std::string mutated = dir + "/mutated.h5";
  int ok = 0, errors = 0;
  const int kIterations = 400;
  for (int it = 0; it < kIterations; ++it) {
    std::string bytes = original;
    const int mode = it % 4;
    if (mode == 3) {
      // Truncate at a random point.
      bytes.resize(
          std::uniform_int_distribution<size_t>(0, bytes.size() - 1)(rng));
    } else {
      // Flip 1, 4 or 16 random bytes.
      const int flips = mode == 0 ? 1 : mode == 1 ? 4 : 16;
      for (int f = 0; f < flips; ++f) {
        const size_t pos =
            std::uniform_int_distribution<size_t>(0, bytes.size() - 1)(rng);
        bytes[pos] = static_cast<char>(rng() & 0xff);
      }
    }
    WriteAll(mutated, bytes);
    const int result = ProbeInChild(mutated);
    if (result == 0) {
      ++ok;
    } else if (result == 1) {
      ++errors;
    } else {
      const std::string keep = dir + "/failure_" + std::to_string(it) + ".h5";
      WriteAll(keep, bytes);
      ADD_FAILURE() << "iteration " << it << " (mode " << mode << "): "
                    << (result == 2   ? "inconsistent result"
                        : result == 3 ? "exception other than regnet::Error"
                        : result == 99
                            ? "hang (> 20 s)"
                            : "crash, signal " + std::to_string(result - 100))
                    << "; set REGNET_FUZZ_KEEP=1 to keep " << keep;
      if (std::getenv("REGNET_FUZZ_KEEP")) {
        std::error_code ec;
        std::filesystem::copy_file(
            keep, "/tmp/" + std::filesystem::path(keep).filename().string(),
            std::filesystem::copy_options::overwrite_existing, ec);
      }
    }
  }
  // Both outcomes occur: mutations in unused bytes are harmless, others not.
  EXPECT_GT(errors, 0);
  EXPECT_GT(ok, 0);
  std::printf("fuzz: %d clean reads, %d clean errors of %d mutations\n", ok,
              errors, kIterations);
}

TEST(DemonFuzz, MutatedPayloadsFailCleanly) {
  const Frame f = SmallFrame(3);
  const std::vector<uint8_t> webp_lossy = EncodeWebp(f.image, 90, false);
  const std::vector<uint8_t> webp_lossless = EncodeWebp(f.image, 90, true);
  const std::vector<uint8_t> lz4 = EncodeLz4HalfDepth(f.depth);
  std::mt19937 rng(99);
  for (int it = 0; it < 600; ++it) {
    const std::vector<uint8_t>& source = it % 3 == 0   ? webp_lossy
                                         : it % 3 == 1 ? webp_lossless
                                                       : lz4;
    std::vector<uint8_t> bytes = source;
    const int flips = 1 + it % 8;
    for (int k = 0; k < flips; ++k) {
      bytes[std::uniform_int_distribution<size_t>(0, bytes.size() - 1)(rng)] =
          static_cast<uint8_t>(rng());
    }
    if (it % 5 == 0) bytes.resize(bytes.size() * (it % 7) / 7 + 1);
    try {
      if (it % 3 == 2) {
        const ImageF d =
            DecodeLz4HalfDepth(bytes.data(), bytes.size(), 16, 12, "f");
        EXPECT_EQ(d.size(), 16u * 12u);
      } else {
        const ImageRgb8 im = DecodeWebp(bytes.data(), bytes.size(), "f");
        EXPECT_EQ(im.size(), static_cast<size_t>(im.width()) * im.height() * 3);
      }
    } catch (const Error&) {
    }
  }
}

}  // namespace
}  // namespace regnet
