#include "loaders/io/demon_h5_writer.h"

#include <filesystem>
#include <set>
#include <vector>

#include "core/util/check.h"
#include "core/util/file_util.h"
#include "loaders/io/demon_codec.h"
#include "loaders/io/demon_h5_util.h"

namespace regnet {
namespace {

struct EncodedView {
  std::vector<uint8_t> image;
  std::vector<uint8_t> depth;
  int width = 0;
  int height = 0;
  double camera[17];
};

EncodedView EncodeView(const Frame& frame, const WriteOptions& options,
                       const std::string& context) {
  EncodedView view;
  REGNET_CHECK(frame.image.channels() == 3 && !frame.image.empty())
      << context << ": expected a non-empty RGB8 image";
  view.width = frame.image.width();
  view.height = frame.image.height();
  view.image = EncodeWebp(frame.image, options.webp_quality, options.lossless,
                          options.webp_method);
  if (frame.depth.empty()) {
    view.depth = EncodeLz4HalfDepth(ImageF(view.width, view.height, 1, 0.f));
  } else {
    REGNET_CHECK(frame.depth.width() == view.width &&
                 frame.depth.height() == view.height &&
                 frame.depth.channels() == 1)
        << context << ": depth is " << frame.depth.width() << " x "
        << frame.depth.height() << ", expected the image size " << view.width
        << " x " << view.height;
    view.depth = EncodeLz4HalfDepth(frame.depth);
  }
  const PinholeCamera& c = frame.camera;
  view.camera[0] = c.fx;
  view.camera[1] = c.fy;
  view.camera[2] = c.skew;
  view.camera[3] = c.cx;
  view.camera[4] = c.cy;
  for (int col = 0; col < 3; ++col) {
    for (int row = 0; row < 3; ++row) {
      view.camera[5 + 3 * col + row] = frame.cam_from_world.rotation(row, col);
    }
  }
  for (int i = 0; i < 3; ++i) {
    view.camera[14 + i] = frame.cam_from_world.translation(i);
  }
  return view;
}

// An object creation property list without HDF5's object timestamps: with them,
// two runs that write identical pairs give different bytes, and `regnet synth`
// promises byte-identical files for a seed.
h5::Handle NoTimesCreationList(hid_t list_class, const std::string& context) {
  h5::Handle plist = h5::Check(H5Pcreate(list_class), context,
                               "cannot create a property list");
  h5::CheckStatus(H5Pset_obj_track_times(plist.get(), 0), context,
                  "cannot disable object timestamps");
  return plist;
}

// The creation property lists every object of a pair uses, made once per
// file rather than once per object.
struct CreationLists {
  h5::Handle group;
  h5::Handle dataset;
};

// Creates and writes a 1-D int8 dataset; returns it open for its attributes.
h5::Handle WriteBytesDataset(hid_t group, const char* name,
                             const std::vector<uint8_t>& bytes, hid_t dcpl,
                             const std::string& context) {
  const hsize_t n = bytes.size();
  h5::Handle space = h5::Check(H5Screate_simple(1, &n, nullptr), context,
                               "cannot create space");
  h5::Handle ds =
      h5::Check(H5Dcreate2(group, name, H5T_STD_I8LE, space.get(), H5P_DEFAULT,
                           dcpl, H5P_DEFAULT),
                context, std::string("cannot create dataset ") + name);
  h5::CheckStatus(H5Dwrite(ds.get(), H5T_NATIVE_SCHAR, H5S_ALL, H5S_ALL,
                           H5P_DEFAULT, bytes.data()),
                  context, std::string("cannot write dataset ") + name);
  return ds;
}

void WriteView(hid_t t0, const char* view_name, const EncodedView& view,
               const CreationLists& lists, const std::string& context) {
  const std::string where = context + "/" + view_name;
  h5::Handle group = h5::Check(
      H5Gcreate2(t0, view_name, H5P_DEFAULT, lists.group.get(), H5P_DEFAULT),
      where, "cannot create the view group");
  {
    h5::Handle ds = WriteBytesDataset(group.get(), "image", view.image,
                                      lists.dataset.get(), where);
    h5::WriteFixedStringAttribute(ds.get(), "format", "webp", H5T_STR_NULLPAD);
  }
  {
    h5::Handle ds = WriteBytesDataset(group.get(), "depth", view.depth,
                                      lists.dataset.get(), where);
    h5::WriteFixedStringAttribute(ds.get(), "depth_metric", "camera_z",
                                  H5T_STR_NULLPAD);
    h5::WriteInt32Attribute(ds.get(), "extents", {view.height, view.width});
    h5::WriteFixedStringAttribute(ds.get(), "format", "lz4half",
                                  H5T_STR_NULLPAD);
  }
  {
    const hsize_t n = 17;
    h5::Handle space = h5::Check(H5Screate_simple(1, &n, nullptr), where,
                                 "cannot create space");
    h5::Handle ds =
        h5::Check(H5Dcreate2(group.get(), "camera", H5T_IEEE_F64LE, space.get(),
                             H5P_DEFAULT, lists.dataset.get(), H5P_DEFAULT),
                  where, "cannot create dataset camera");
    h5::CheckStatus(H5Dwrite(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL,
                             H5P_DEFAULT, view.camera),
                    where, "cannot write dataset camera");
    // DeMoN's own files store this one as a variable-length string; a
    // fixed-length one (which DeMoN's reader accepts like every string kind)
    // keeps the file free of HDF5's global heap, whose corruption crashes
    // HDF5 1.10's reader inside H5HG_read / H5T__conv_vlen (found by
    // tests/loaders/demon_fuzz_test).
    h5::WriteFixedStringAttribute(ds.get(), "format", "pinhole",
                                  H5T_STR_NULLPAD);
  }
}

// A pair compressed for the file, waiting to be inserted.
struct EncodedPair : PairWriter::Encoded {
  std::string name;
  std::string context;
  EncodedView v0, v1;
};

class DemonH5Writer : public PairWriter {
 public:
  DemonH5Writer(const std::string& path, const WriteOptions& options)
      : options_(options), output_(path) {
    std::error_code ec;
    REGNET_CHECK(options_.overwrite || !std::filesystem::exists(path, ec))
        << path << ": already exists (expected a new file)";
    // (Not options_.Check(): that lives in dataset.cc, which the ASan fuzz
    // build does not compile.)
    REGNET_CHECK(options_.webp_quality >= 0 && options_.webp_quality <= 100)
        << "WebP quality must be in [0, 100], got " << options_.webp_quality;
    REGNET_CHECK(options_.webp_method >= 0 && options_.webp_method <= 6)
        << "WebP method must be in [0, 6], got " << options_.webp_method;
    auto lock = h5::Lock();
    // The HDF5 1.8 file format (superblock v2, object header v2): readable by
    // DeMoN's HDF5 1.8 reader, and its metadata carries checksums, so a
    // corrupted file fails cleanly instead of reaching unchecked parsing code.
    h5::Handle fapl = h5::Check(H5Pcreate(H5P_FILE_ACCESS), path,
                                "cannot create a property list");
    h5::CheckStatus(
        H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18), path,
        "cannot select the HDF5 1.8 file format");
    // The root group takes its creation properties from the file's.
    h5::Handle fcpl = NoTimesCreationList(H5P_FILE_CREATE, path);
    file_ = h5::Check(H5Fcreate(output_.tmp_path().c_str(), H5F_ACC_EXCL,
                                fcpl.get(), fapl.get()),
                      path, "cannot create the HDF5 file");
    lists_.group = NoTimesCreationList(H5P_GROUP_CREATE, path);
    lists_.dataset = NoTimesCreationList(H5P_DATASET_CREATE, path);
  }

  ~DemonH5Writer() override {
    auto lock = h5::Lock();
    lists_ = {};
    file_.Reset();
    // output_ removes the temporary file unless committed.
  }

  void Write(const ImagePair& pair) override { Insert(*EncodePair(pair)); }

  std::unique_ptr<Encoded> Encode(const ImagePair& pair) const override {
    return EncodePair(pair);
  }

  void WriteEncoded(std::unique_ptr<Encoded> encoded) override {
    const auto* pair = dynamic_cast<const EncodedPair*>(encoded.get());
    REGNET_CHECK(pair != nullptr)
        << output_.path() << ": WriteEncoded got a pair another writer encoded";
    Insert(*pair);
  }

  void Commit() override {
    {
      auto lock = h5::Lock();
      REGNET_CHECK(file_.valid()) << output_.path() << ": already committed";
      h5::CheckStatus(H5Fclose(file_.Release()), output_.path(),
                      "cannot close the HDF5 file");
    }
    output_.Commit();
  }

 private:
  // WebP / LZ4 compression, outside the HDF5 lock (thread-safe).
  std::unique_ptr<EncodedPair> EncodePair(const ImagePair& pair) const {
    auto encoded = std::make_unique<EncodedPair>();
    encoded->name = pair.name;
    encoded->context = output_.path() + ": pair '" + pair.name + "'";
    encoded->v0 = EncodeView(pair.v0, options_, encoded->context + ": v0");
    encoded->v1 = EncodeView(pair.v1, options_, encoded->context + ": v1");
    return encoded;
  }

  // The HDF5 part, under the process-wide lock.
  void Insert(const EncodedPair& pair) {
    const std::string group_name = DemonGroupName(pair.name);
    const std::string& context = pair.context;
    const EncodedView& v0 = pair.v0;
    const EncodedView& v1 = pair.v1;

    auto lock = h5::Lock();
    REGNET_CHECK(file_.valid()) << context << ": writer already committed";
    REGNET_CHECK(written_.insert(group_name).second)
        << context << ": a pair with group name '" << group_name
        << "' was already written";
    // Each level is created explicitly (not as intermediate groups) so that all
    // of them get the timestamp-free creation list.
    const hid_t gcpl = lists_.group.get();
    const std::string group_path = "/" + group_name;
    h5::Handle top = h5::Check(H5Gcreate2(file_.get(), group_path.c_str(),
                                          H5P_DEFAULT, gcpl, H5P_DEFAULT),
                               context, "cannot create group " + group_path);
    h5::Handle frames = h5::Check(
        H5Gcreate2(top.get(), "frames", H5P_DEFAULT, gcpl, H5P_DEFAULT),
        context, "cannot create group " + group_path + "/frames");
    const std::string t0_path = group_path + "/frames/t0";
    h5::Handle t0 = h5::Check(
        H5Gcreate2(frames.get(), "t0", H5P_DEFAULT, gcpl, H5P_DEFAULT), context,
        "cannot create group " + t0_path);
    h5::WriteInt32Attribute(t0.get(), "viewpoint_pairs", {0, 1});
    WriteView(t0.get(), "v0", v0, lists_, context);
    WriteView(t0.get(), "v1", v1, lists_, context);
  }

  WriteOptions options_;
  AtomicOutput output_;
  h5::Handle file_;
  CreationLists lists_;  // under the HDF5 lock, like file_
  std::set<std::string> written_;
};

}  // namespace

std::string DemonGroupName(const std::string& pair_name) {
  REGNET_CHECK(!pair_name.empty()) << "cannot write a pair with an empty name";
  std::string name = pair_name;
  for (char& ch : name) {
    if (ch == '/') ch = '_';
  }
  if (name[0] == '.') name = "_" + name;
  return name;
}

std::unique_ptr<PairWriter> CreateDemonH5Writer(const std::string& path,
                                                const WriteOptions& options) {
  return std::make_unique<DemonH5Writer>(path, options);
}

}  // namespace regnet
