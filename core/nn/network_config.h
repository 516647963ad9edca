#pragma once

#include <array>
#include <string>
#include <vector>

namespace regnet {

// How the Jacobian Prediction Network's output is used at level 0.
enum class JacobianMode {
  // No JPN: the numerical Jacobian (Eq. 7) everywhere ("learned-feature"
  // models).
  kNumerical,
  // The paper: the JPN predicts dr/ddelta, C x 6 entries per pixel.
  kLearnedPose,
  // Ablation: the JPN predicts df2/du, df2/dv (2 x C entries per pixel),
  // chained with the analytic warp derivative d(u,v)/ddelta (Eq. 5 with
  // learned gradients).
  kLearnedFeatureGradient,
};
const char* JacobianModeName(JacobianMode mode);
// "numerical", "learned" (= learned-pose), "learned-pose", "feature-gradient".
JacobianMode ParseJacobianMode(const std::string& name);

// The sizes of RegNet's networks. One code path; the named presets differ only
// in numbers. Feature level l (0 = coarsest) has resolution input / 2^(5 - l):
// for the paper's 512x384 input l0 16x12, l1 32x24, l2 64x48, l3 128x96 (the
// paper's "192x128" figure read as 1/4 of the input).
struct NetworkConfig {
  // Preset name ("paper", "cpu", "tiny") or "custom".
  std::string name = "cpu";
  // Network input size; pairs are resized to it. Multiples of 32.
  int input_width = 256;
  int input_height = 192;
  // U-Net encoder widths at scales 1/1, 1/2, ..., 1/32 (6 entries).
  std::vector<int> encoder_channels = {8, 16, 16, 32, 32, 64};
  // Decoder block widths at l0..l3 (scales 1/32, 1/16, 1/8, 1/4).
  std::array<int, 4> decoder_channels = {64, 32, 16, 16};
  // Output feature channels C at l0..l3 (paper: 256, 128, 64, 32).
  std::array<int, 4> feature_channels = {64, 32, 16, 8};
  // Binomial smoothing kernel before each 2x average pooling: 3 or 5.
  int blur_kernel_size = 3;
  // Jacobian Prediction Network: width and number of residual blocks (paper:
  // 4).
  int jpn_channels = 64;
  int jpn_blocks = 4;
  // What the JPN predicts; kNumerical = the model has no JPN.
  JacobianMode jacobian_mode = JacobianMode::kLearnedPose;
  // true: the JPN's output is added to the numerical Jacobian at level 0 (it
  // learns a correction, so an untrained model starts as `regnet-nj`); false:
  // the JPN predicts the whole Jacobian (the paper's wording). With Marquardt
  // damping the step scales as 1 / |J|, so a fresh JPN predicting the whole J
  // throws poses out of the image and training gets no gradient; see
  // docs/ARCHITECTURE.md.
  bool jpn_residual = true;
  // Depth-basis network: number of bases N and its width.
  int depth_bases = 8;
  int depth_channels = 16;

  // Resolution of feature level l (0..3).
  int LevelWidth(int level) const { return input_width >> (5 - level); }
  int LevelHeight(int level) const { return input_height >> (5 - level); }
  bool has_jpn() const { return jacobian_mode != JacobianMode::kNumerical; }

  void Check() const;
  // "key=value" lines; Parse(ToString()) == *this.
  std::string ToString() const;
  static NetworkConfig Parse(const std::string& text);
  // A named preset: "paper", "cpu" or "tiny" (tests); throws for other names.
  static NetworkConfig Preset(const std::string& name);
  bool operator==(const NetworkConfig& other) const;
};

// Names Preset() accepts.
std::vector<std::string> NetworkConfigNames();

}  // namespace regnet
