#include "core/nn/network_config.h"

#include <map>
#include <sstream>

#include "core/util/check.h"

namespace regnet {
namespace {

template <typename Container>
std::string JoinInts(const Container& values) {
  std::ostringstream s;
  for (size_t i = 0; i < values.size(); ++i) s << (i ? "," : "") << values[i];
  return s.str();
}

std::vector<int> SplitInts(const std::string& key, const std::string& text) {
  std::vector<int> out;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    try {
      out.push_back(std::stoi(item));
    } catch (const std::exception&) {
      REGNET_THROW() << "network config: '" << key
                     << "' expects integers, got '" << text << "'";
    }
  }
  return out;
}

int ToInt(const std::string& key, const std::string& text) {
  const std::vector<int> v = SplitInts(key, text);
  REGNET_CHECK(v.size() == 1) << "network config: '" << key
                              << "' expects one integer, got '" << text << "'";
  return v[0];
}

template <size_t N>
std::array<int, N> ToArray(const std::string& key, const std::string& text) {
  const std::vector<int> v = SplitInts(key, text);
  REGNET_CHECK(v.size() == N) << "network config: '" << key << "' expects " << N
                              << " integers, got '" << text << "'";
  std::array<int, N> a;
  for (size_t i = 0; i < N; ++i) a[i] = v[i];
  return a;
}

}  // namespace

const char* JacobianModeName(JacobianMode mode) {
  switch (mode) {
    case JacobianMode::kNumerical:
      return "numerical";
    case JacobianMode::kLearnedPose:
      return "learned-pose";
    case JacobianMode::kLearnedFeatureGradient:
      return "feature-gradient";
  }
  return "?";
}

JacobianMode ParseJacobianMode(const std::string& name) {
  if (name == "numerical") return JacobianMode::kNumerical;
  if (name == "learned" || name == "learned-pose")
    return JacobianMode::kLearnedPose;
  if (name == "feature-gradient") return JacobianMode::kLearnedFeatureGradient;
  REGNET_THROW() << "unknown Jacobian mode '" << name
                 << "' (expected learned, learned-pose, feature-gradient or "
                    "numerical)";
}

void NetworkConfig::Check() const {
  REGNET_CHECK(input_width >= 32 && input_height >= 32 &&
               input_width % 32 == 0 && input_height % 32 == 0)
      << "network config '" << name
      << "': input size must be a positive multiple "
      << "of 32 (five 2x poolings), got " << input_width << "x" << input_height;
  REGNET_CHECK(encoder_channels.size() == 6)
      << "network config '" << name
      << "': encoder_channels needs 6 entries (scales "
      << "1/1 .. 1/32), got " << encoder_channels.size();
  for (int c : encoder_channels) {
    REGNET_CHECK(c > 0) << "network config '" << name
                        << "': encoder widths must be > 0";
  }
  for (int l = 0; l < 4; ++l) {
    REGNET_CHECK(decoder_channels[l] > 0 && feature_channels[l] > 0)
        << "network config '" << name << "': level " << l
        << " decoder / feature widths must be > 0";
  }
  REGNET_CHECK(blur_kernel_size == 3 || blur_kernel_size == 5)
      << "network config '" << name
      << "': blur_kernel_size must be 3 or 5, got " << blur_kernel_size;
  REGNET_CHECK(jpn_channels > 0 && jpn_blocks >= 1)
      << "network config '" << name << "': JPN needs width > 0 and >= 1 block";
  REGNET_CHECK(depth_bases >= 1 && depth_channels > 0)
      << "network config '" << name
      << "': depth net needs >= 1 basis and width > 0";
}

std::string NetworkConfig::ToString() const {
  std::ostringstream s;
  s << "name=" << name << "\n"
    << "input_width=" << input_width << "\n"
    << "input_height=" << input_height << "\n"
    << "encoder_channels=" << JoinInts(encoder_channels) << "\n"
    << "decoder_channels=" << JoinInts(decoder_channels) << "\n"
    << "feature_channels=" << JoinInts(feature_channels) << "\n"
    << "blur_kernel_size=" << blur_kernel_size << "\n"
    << "jpn_channels=" << jpn_channels << "\n"
    << "jpn_blocks=" << jpn_blocks << "\n"
    << "jacobian_mode=" << JacobianModeName(jacobian_mode) << "\n"
    << "jpn_residual=" << (jpn_residual ? 1 : 0) << "\n"
    << "depth_bases=" << depth_bases << "\n"
    << "depth_channels=" << depth_channels << "\n";
  return s.str();
}

NetworkConfig NetworkConfig::Parse(const std::string& text) {
  NetworkConfig c;
  std::stringstream s(text);
  std::string line;
  while (std::getline(s, line)) {
    if (line.empty()) continue;
    const size_t eq = line.find('=');
    REGNET_CHECK(eq != std::string::npos)
        << "network config: expected key=value, got '" << line << "'";
    const std::string key = line.substr(0, eq);
    const std::string value = line.substr(eq + 1);
    if (key == "name") {
      c.name = value;
    } else if (key == "input_width") {
      c.input_width = ToInt(key, value);
    } else if (key == "input_height") {
      c.input_height = ToInt(key, value);
    } else if (key == "encoder_channels") {
      c.encoder_channels = SplitInts(key, value);
    } else if (key == "decoder_channels") {
      c.decoder_channels = ToArray<4>(key, value);
    } else if (key == "feature_channels") {
      c.feature_channels = ToArray<4>(key, value);
    } else if (key == "blur_kernel_size") {
      c.blur_kernel_size = ToInt(key, value);
    } else if (key == "jpn_channels") {
      c.jpn_channels = ToInt(key, value);
    } else if (key == "jpn_blocks") {
      c.jpn_blocks = ToInt(key, value);
    } else if (key == "jacobian_mode") {
      c.jacobian_mode = ParseJacobianMode(value);
    } else if (key == "jpn_residual") {
      c.jpn_residual = ToInt(key, value) != 0;
    } else if (key == "depth_bases") {
      c.depth_bases = ToInt(key, value);
    } else if (key == "depth_channels") {
      c.depth_channels = ToInt(key, value);
    } else {
      REGNET_THROW() << "network config: unknown key '" << key << "'";
    }
  }
  c.Check();
  return c;
}

NetworkConfig NetworkConfig::Preset(const std::string& name) {
  NetworkConfig c;  // defaults are the cpu preset
  if (name == "cpu") {
  } else if (name == "paper") {
    c.name = "paper";
    c.input_width = 512;
    c.input_height = 384;
    c.encoder_channels = {16, 32, 64, 128, 256, 256};
    c.decoder_channels = {256, 128, 64, 32};
    c.feature_channels = {256, 128, 64, 32};
    c.jpn_channels = 256;
    c.depth_bases = 32;
    c.depth_channels = 64;
  } else if (name == "tiny") {
    c.name = "tiny";
    c.input_width = 128;
    c.input_height = 96;
    c.encoder_channels = {4, 4, 8, 8, 8, 8};
    c.decoder_channels = {8, 8, 8, 8};
    c.feature_channels = {8, 4, 4, 4};
    c.jpn_channels = 8;
    c.jpn_blocks = 2;
    c.depth_bases = 4;
    c.depth_channels = 4;
  } else {
    REGNET_THROW() << "unknown network config '" << name
                   << "' (expected paper, cpu "
                   << "or tiny)";
  }
  c.Check();
  return c;
}

bool NetworkConfig::operator==(const NetworkConfig& o) const {
  return ToString() == o.ToString();
}

std::vector<std::string> NetworkConfigNames() {
  return {"paper", "cpu", "tiny"};
}

}  // namespace regnet
