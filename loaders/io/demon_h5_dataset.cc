#include "loaders/io/demon_h5_dataset.h"

#include <cmath>
#include <utility>
#include <vector>

#include "core/util/check.h"
#include "loaders/io/demon_codec.h"
#include "loaders/io/demon_h5_util.h"

namespace regnet {
namespace {

// One view as stored: the encoded bytes, read under the HDF5 lock and decoded
// outside it.
struct RawView {
  std::string context;  // "file: pair 'x': v0"
  std::vector<uint8_t> image_bytes;
  std::vector<uint8_t> depth_bytes;
  int depth_width = 0;
  int depth_height = 0;
  bool ray_length = false;
  std::vector<double> camera;  // 17 values
};

struct PairEntry {
  std::string group;
  int view0 = 0;
  int view1 = 1;
};

// The path of image / depth for sub-view 0: the dataset itself, or "<name>/0"
// when the view stores sub-views as a group of datasets.
std::string SubViewPath(hid_t view, const std::string& name,
                        const std::string& context) {
  const H5O_type_t type = h5::ObjectType(view, name);
  if (type == H5O_TYPE_DATASET) return name;
  if (type == H5O_TYPE_GROUP) {
    const std::string sub = name + "/0";
    REGNET_CHECK(h5::ObjectType(view, sub) == H5O_TYPE_DATASET)
        << context << ": '" << name
        << "' is a group of sub-views but has no dataset '0'";
    return sub;
  }
  REGNET_THROW() << context << ": missing dataset '" << name << "'";
}

RawView ReadRawView(hid_t t0, int view_index, const std::string& context) {
  RawView raw;
  const std::string view_name = "v" + std::to_string(view_index);
  raw.context = context + ": " + view_name;
  REGNET_CHECK(h5::ObjectType(t0, view_name) == H5O_TYPE_GROUP)
      << context << ": missing view group frames/t0/" << view_name;
  h5::Handle view = h5::Check(H5Gopen2(t0, view_name.c_str(), H5P_DEFAULT),
                              raw.context, "cannot open the view group");

  {
    const std::string path = SubViewPath(view.get(), "image", raw.context);
    const std::string where = raw.context + "/" + path;
    h5::Handle ds = h5::Check(H5Dopen2(view.get(), path.c_str(), H5P_DEFAULT),
                              where, "cannot open the dataset");
    const std::string format =
        h5::ReadStringAttribute(ds.get(), "format", where);
    REGNET_CHECK(format == "webp")
        << where << ": format is '" << format << "', expected 'webp'";
    raw.image_bytes = h5::ReadBytes(ds.get(), where);
  }
  {
    const std::string path = SubViewPath(view.get(), "depth", raw.context);
    const std::string where = raw.context + "/" + path;
    h5::Handle ds = h5::Check(H5Dopen2(view.get(), path.c_str(), H5P_DEFAULT),
                              where, "cannot open the dataset");
    const std::string format =
        h5::ReadStringAttribute(ds.get(), "format", where);
    REGNET_CHECK(format == "lz4half")
        << where << ": format is '" << format << "', expected 'lz4half'";
    // DeMoN's default when the attribute is absent would be undefined; its
    // reader requires it, so do we.
    const std::string metric =
        h5::ReadStringAttribute(ds.get(), "depth_metric", where);
    REGNET_CHECK(metric == "camera_z" || metric == "ray_length")
        << where << ": depth_metric is '" << metric
        << "', expected 'camera_z' or 'ray_length'";
    raw.ray_length = metric == "ray_length";
    const std::vector<int64_t> extents =
        h5::ReadIntAttribute(ds.get(), "extents", where);
    REGNET_CHECK(extents.size() == 2 && extents[0] > 0 && extents[1] > 0 &&
                 extents[0] <= 65535 && extents[1] <= 65535)
        << where << ": extents must be int [height width] with positive values";
    raw.depth_height = static_cast<int>(extents[0]);
    raw.depth_width = static_cast<int>(extents[1]);
    raw.depth_bytes = h5::ReadBytes(ds.get(), where);
  }
  {
    const std::string where = raw.context + "/camera";
    REGNET_CHECK(h5::ObjectType(view.get(), "camera") == H5O_TYPE_DATASET)
        << raw.context << ": missing dataset 'camera'";
    h5::Handle ds = h5::Check(H5Dopen2(view.get(), "camera", H5P_DEFAULT),
                              where, "cannot open the dataset");
    const std::string format =
        h5::ReadStringAttribute(ds.get(), "format", where);
    REGNET_CHECK(format == "pinhole")
        << where << ": format is '" << format << "', expected 'pinhole'";
    raw.camera = h5::ReadDoubles(ds.get(), 17, where + " (float64[17])");
  }
  return raw;
}

// Decodes one view outside the HDF5 lock; without `decode_image` the image
// stays empty (its header is still checked against the depth's size).
Frame DecodeView(const RawView& raw, bool decode_image) {
  Frame frame;
  const std::vector<double>& c = raw.camera;
  for (double v : c) {
    REGNET_CHECK(std::isfinite(v))
        << raw.context << "/camera: non-finite camera parameter";
  }
  // fx fy skew cx cy, R column-major, t.
  frame.camera.fx = c[0];
  frame.camera.fy = c[1];
  frame.camera.skew = c[2];
  frame.camera.cx = c[3];
  frame.camera.cy = c[4];
  REGNET_CHECK(frame.camera.fx != 0 && frame.camera.fy != 0)
      << raw.context << "/camera: focal length must be non-zero, got fx "
      << c[0] << " fy " << c[1];
  for (int col = 0; col < 3; ++col) {
    for (int row = 0; row < 3; ++row) {
      frame.cam_from_world.rotation(row, col) = c[5 + 3 * col + row];
    }
  }
  frame.cam_from_world.translation = Eigen::Vector3d(c[14], c[15], c[16]);

  WebpSize image_size;
  if (decode_image) {
    frame.image = DecodeWebp(raw.image_bytes.data(), raw.image_bytes.size(),
                             raw.context + "/image");
    image_size = {frame.image.width(), frame.image.height()};
  } else {
    image_size = ReadWebpSize(raw.image_bytes.data(), raw.image_bytes.size(),
                              raw.context + "/image");
  }
  frame.depth = DecodeLz4HalfDepth(raw.depth_bytes.data(),
                                   raw.depth_bytes.size(), raw.depth_width,
                                   raw.depth_height, raw.context + "/depth");
  REGNET_CHECK(frame.depth.width() == image_size.width &&
               frame.depth.height() == image_size.height)
      << raw.context << ": depth extents " << frame.depth.height() << " x "
      << frame.depth.width() << " differ from the image's " << image_size.height
      << " x " << image_size.width;
  if (raw.ray_length) {
    // z = ray length / |K^-1 (x + 0.5, y + 0.5, 1)| (pixel centres).
    const Eigen::Matrix3d k_inv = frame.camera.KInverse();
    for (int y = 0; y < frame.depth.height(); ++y) {
      for (int x = 0; x < frame.depth.width(); ++x) {
        float& d = frame.depth.at(x, y);
        if (d <= 0.f) continue;
        const double norm =
            (k_inv * Eigen::Vector3d(x + 0.5, y + 0.5, 1.0)).norm();
        d = static_cast<float>(d / norm);
      }
    }
  }
  return frame;
}

class DemonH5Dataset : public PairDataset {
 public:
  explicit DemonH5Dataset(std::string path) : path_(std::move(path)) {
    auto lock = h5::Lock();
    try {
      Open();
    } catch (...) {
      file_.Reset();  // under the lock, unlike the member's own destructor
      throw;
    }
  }

  ~DemonH5Dataset() override {
    auto lock = h5::Lock();
    file_.Reset();
  }

  const std::string& path() const override { return path_; }
  const std::vector<std::string>& PairNames() const override { return names_; }

  ImagePair ReadPair(size_t index) const override { return Read(index, true); }
  ImagePair ReadPairGeometry(size_t index) const override {
    return Read(index, false);
  }

 private:
  ImagePair Read(size_t index, bool decode_images) const {
    REGNET_CHECK(index < entries_.size())
        << path_ << ": pair index " << index << " out of range ("
        << entries_.size() << " pairs)";
    const PairEntry& entry = entries_[index];
    const std::string context = path_ + ": pair '" + names_[index] + "'";
    RawView raw0, raw1;
    {
      auto lock = h5::Lock();
      const std::string t0_path = "/" + entry.group + "/frames/t0";
      h5::Handle t0 =
          h5::Check(H5Gopen2(file_.get(), t0_path.c_str(), H5P_DEFAULT),
                    context, "cannot open frames/t0");
      raw0 = ReadRawView(t0.get(), entry.view0, context);
      raw1 = ReadRawView(t0.get(), entry.view1, context);
    }
    ImagePair pair;
    pair.name = names_[index];
    pair.v0 = DecodeView(raw0, decode_images);
    pair.v1 = DecodeView(raw1, decode_images);
    return pair;
  }

  // Lists the pairs; runs under the HDF5 lock.
  void Open() {
    const htri_t is_hdf5 = H5Fis_hdf5(path_.c_str());
    if (is_hdf5 <= 0) {
      h5::LastError();
      REGNET_THROW() << path_ << ": not a readable HDF5 file";
    }
    file_ =
        h5::Check(H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), path_,
                  "cannot open the HDF5 file (truncated or corrupt?)");
    h5::Handle root = h5::Check(H5Gopen2(file_.get(), "/", H5P_DEFAULT), path_,
                                "cannot open the root group");
    for (const std::string& group : h5::ListMembers(root.get(), path_)) {
      if (group.empty() || group[0] == '.') continue;  // reserved
      if (h5::ObjectType(root.get(), group) != H5O_TYPE_GROUP) continue;
      const std::string context = path_ + ": group '" + group + "'";
      const std::string t0_path = group + "/frames/t0";
      REGNET_CHECK(h5::ObjectType(root.get(), t0_path) == H5O_TYPE_GROUP)
          << context << ": missing group frames/t0";
      h5::Handle t0 =
          h5::Check(H5Gopen2(root.get(), t0_path.c_str(), H5P_DEFAULT), context,
                    "cannot open frames/t0");
      std::vector<int64_t> pairs = {0, 1};
      if (h5::HasAttribute(t0.get(), "viewpoint_pairs")) {
        pairs = h5::ReadIntAttribute(t0.get(), "viewpoint_pairs",
                                     context + "/frames/t0");
        REGNET_CHECK(pairs.size() % 2 == 0)
            << context << "/frames/t0: viewpoint_pairs has " << pairs.size()
            << " values, expected pairs [a0 b0 a1 b1 ...]";
      }
      const size_t num_pairs = pairs.size() / 2;
      for (size_t i = 0; i < num_pairs; ++i) {
        for (int k = 0; k < 2; ++k) {
          const int64_t v = pairs[2 * i + k];
          REGNET_CHECK(v >= 0 && v < 100000)
              << context << "/frames/t0: bad viewpoint index " << v
              << " in viewpoint_pairs";
        }
        PairEntry entry;
        entry.group = group;
        entry.view0 = static_cast<int>(pairs[2 * i]);
        entry.view1 = static_cast<int>(pairs[2 * i + 1]);
        entries_.push_back(entry);
        names_.push_back(num_pairs == 1 ? group
                                        : group + "/" + std::to_string(i));
      }
    }
  }

  std::string path_;
  h5::Handle file_;
  std::vector<PairEntry> entries_;
  std::vector<std::string> names_;
};

}  // namespace

std::unique_ptr<PairDataset> OpenDemonH5Dataset(const std::string& path) {
  return std::make_unique<DemonH5Dataset>(path);
}

}  // namespace regnet
