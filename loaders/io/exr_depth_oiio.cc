// libregnet_exr.so: ExrDepthCodec (loaders/io/exr_depth.h) on OpenImageIO.
#include <OpenImageIO/imageio.h>

#include "core/util/check.h"
#include "loaders/io/exr_depth.h"

namespace regnet {
namespace {

class OiioExrDepthCodec : public ExrDepthCodec {
 public:
  void Write(const std::string& path, const ImageF& depth) const override {
    auto out = OIIO::ImageOutput::create(path);
    REGNET_CHECK(out) << path
                      << ": cannot create an EXR writer: " << OIIO::geterror();
    OIIO::ImageSpec spec(depth.width(), depth.height(), 1,
                         OIIO::TypeDesc::FLOAT);
    spec.channelnames = {"Y"};
    spec.attribute("compression", "zip");
    // OpenEXR's capDate would be the current time.
    spec.attribute("DateTime", "");
    REGNET_CHECK(out->open(path, spec))
        << path << ": cannot open: " << out->geterror();
    REGNET_CHECK(out->write_image(OIIO::TypeDesc::FLOAT, depth.data()))
        << path << ": cannot write: " << out->geterror();
    REGNET_CHECK(out->close()) << path << ": cannot close: " << out->geterror();
  }

  ImageF Read(const std::string& path, int* channels) const override {
    auto in = OIIO::ImageInput::open(path);
    REGNET_CHECK(in) << path << ": cannot read EXR: " << OIIO::geterror();
    const OIIO::ImageSpec& spec = in->spec();
    REGNET_CHECK(spec.depth == 1)
        << path << ": expected a 2-D image, got a volume";
    *channels = spec.nchannels;
    ImageF depth(spec.width, spec.height, 1);
    REGNET_CHECK(
        in->read_image(0, 0, 0, 1, OIIO::TypeDesc::FLOAT, depth.data()))
        << path << ": cannot decode EXR: " << in->geterror();
    in->close();
    return depth;
  }
};

}  // namespace
}  // namespace regnet

extern "C" __attribute__((visibility("default"))) const regnet::ExrDepthCodec*
RegnetExrDepthCodec(int abi_version) {
  static const regnet::OiioExrDepthCodec codec;
  return abi_version == regnet::kExrDepthCodecAbiVersion ? &codec : nullptr;
}
