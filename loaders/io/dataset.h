#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/geometry/image_pair.h"
#include "core/util/check.h"

namespace regnet {

// A read-only collection of image pairs: a DeMoN .h5 file, a TUM RGB-D sequence
// or a converted directory. Pairs are read one at a time (DeMoN's training
// files are tens of GB). ReadPair may be called from several threads at once.
class PairDataset {
 public:
  virtual ~PairDataset() = default;

  // The file or directory this dataset was opened from.
  virtual const std::string& path() const = 0;
  // Pair names in dataset order (DeMoN: top-level group names, sorted, "." ones
  // skipped; a group with several viewpoint pairs yields "<group>/<i>" names).
  virtual const std::vector<std::string>& PairNames() const = 0;
  size_t NumPairs() const { return PairNames().size(); }
  // Reads and decodes pair `index`; throws regnet::Error naming the file, the
  // pair and what was wrong.
  virtual ImagePair ReadPair(size_t index) const = 0;
  // ReadPair for callers that need no pixels (`regnet info`): formats that
  // can skip decoding the images (DeMoN .h5) leave them empty, and then the
  // depth has their size. Everything else is read and checked as ReadPair
  // does.
  virtual ImagePair ReadPairGeometry(size_t index) const {
    return ReadPair(index);
  }
  // Index of the pair with this name; throws when absent.
  size_t IndexOf(const std::string& name) const;
};

// Options for how TUM sequences are opened (DeMoN files need none).
struct DatasetOptions {
  // TUM: pair frame i with frame i + stride.
  int tum_stride = 1;
  // TUM: explicit pairs "t0:t1,t0:t1" of rgb timestamps; overrides the stride.
  std::string tum_pairs;
  // TUM: intrinsics "fx,fy,cx,cy"; empty = the fr1/fr2/fr3 default from the
  // path.
  std::string tum_intrinsics;

  void Check() const;
};

// Opens a DeMoN .h5 file, a TUM RGB-D directory (has rgb.txt) or a directory
// written by the directory writer (has <pair>/cameras.json). Throws
// regnet::Error when the path does not exist or is none of these.
std::unique_ptr<PairDataset> OpenDataset(const std::string& path,
                                         const DatasetOptions& options = {});

// Options for writing pairs.
struct WriteOptions {
  // DeMoN h5: WebP quality of the images (0-100).
  int webp_quality = 90;
  // DeMoN h5: lossless WebP (images round-trip bit-identically).
  bool lossless = false;
  // DeMoN h5: libwebp's lossy effort, 0 (fastest) .. 6 (smallest files); 4 is
  // libwebp's default. Quality is set by webp_quality either way.
  int webp_method = 4;
  // Replace an existing output (a file, or a directory that is not empty);
  // without it the writer refuses one. The replacement happens at Commit(), so
  // a failed run leaves the old output as it was.
  bool overwrite = false;

  void Check() const;
};

// Writes pairs to a DeMoN .h5 file or a plain directory. Output goes to a
// temporary name and appears under the final name only on Commit(); destroying
// an uncommitted writer removes the temporary output. Write may be called from
// several threads.
class PairWriter {
 public:
  // A pair prepared by Encode() for WriteEncoded().
  class Encoded {
   public:
    virtual ~Encoded() = default;
  };

  virtual ~PairWriter() = default;
  virtual void Write(const ImagePair& pair) = 0;
  virtual void Commit() = 0;

  // Two-phase writing for callers that must fix the order of the pairs in the
  // output (DeMoN files store them in call order) yet compress in parallel:
  // Encode() does the expensive part without touching the output and may run
  // on several threads at once; WriteEncoded(Encode(p)) writes what Write(p)
  // would. The defaults keep a copy of the pair and call Write. (Inline: the
  // ASan fuzz build links the DeMoN writer without dataset.cc.)
  virtual std::unique_ptr<Encoded> Encode(const ImagePair& pair) const {
    auto copy = std::make_unique<CopiedPair>();
    copy->pair = pair;
    return copy;
  }
  virtual void WriteEncoded(std::unique_ptr<Encoded> encoded) {
    const auto* copy = dynamic_cast<const CopiedPair*>(encoded.get());
    REGNET_CHECK(copy != nullptr)
        << "PairWriter::WriteEncoded: the pair was encoded by another writer";
    Write(copy->pair);
  }

 private:
  struct CopiedPair : Encoded {
    ImagePair pair;
  };
};

// A writer for `path`: a DeMoN .h5 file when it ends in ".h5", else a
// directory.
std::unique_ptr<PairWriter> CreatePairWriter(const std::string& path,
                                             const WriteOptions& options = {});

}  // namespace regnet
