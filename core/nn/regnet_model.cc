#include "core/nn/regnet_model.h"

#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <sstream>

#include "core/nn/regnet_model_torch.h"
#include "core/nn/torch_geometry.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "core/util/zip_integrity.h"

namespace regnet {
namespace {

namespace F = torch::nn::functional;

constexpr const char* kConfigKey = "regnet_config";
constexpr const char* kMetadataKey = "regnet_metadata";

std::string ReadString(torch::serialize::InputArchive& archive,
                       const std::string& key, const std::string& path,
                       bool required) {
  c10::IValue value;
  if (!archive.try_read(key, value)) {
    REGNET_CHECK(!required)
        << path << ": not a RegNet model file (no '" << key << "' entry)";
    return "";
  }
  REGNET_CHECK(value.isString())
      << path << ": '" << key << "' is not a string in this model file";
  return value.toStringRef();
}

void LoadArchive(const std::string& bytes, const std::string& path,
                 torch::serialize::InputArchive* archive) {
  // LibTorch's reader does not check the zip's CRC-32s: without this a
  // flipped bit in the tensor data loads silently as a different model.
  VerifyZipIntegrity(bytes, path);
  try {
    archive->load_from(bytes.data(), bytes.size());
  } catch (const std::exception& e) {
    REGNET_THROW() << path << ": cannot read as a LibTorch archive ("
                   << e.what() << ")";
  }
}

ModelInfo InfoFromArchive(torch::serialize::InputArchive& archive,
                          const std::string& bytes, const std::string& path) {
  ModelInfo info;
  info.path = path;
  info.hash = Fnv1a64Hex(bytes);
  const std::string config = ReadString(archive, kConfigKey, path, true);
  try {
    info.config = NetworkConfig::Parse(config);
  } catch (const Error& e) {
    REGNET_THROW() << path << ": bad model configuration: " << e.what();
  }
  info.metadata = ReadString(archive, kMetadataKey, path, false);
  return info;
}

}  // namespace

ModelInfo ReadModelInfo(const std::string& path) {
  const std::string bytes = ReadFile(path);
  torch::serialize::InputArchive archive;
  LoadArchive(bytes, path, &archive);
  return InfoFromArchive(archive, bytes, path);
}

RegNetModelImpl::RegNetModelImpl(const NetworkConfig& config)
    : config_(config) {
  config_.Check();
  fln_ = register_module("fln", FeatureNetwork(config_));
  if (config_.has_jpn())
    jpn_ = register_module("jpn", JacobianNetwork(config_));
  depth_ = register_module("depth", DepthNetwork(config_));
}

ModelInfo SaveModel(RegNetModel& model, const std::string& path,
                    const std::string& metadata) {
  // Save a float32 CPU copy so files do not depend on the training
  // device/dtype.
  RegNetModel copy(model->config());
  {
    torch::NoGradGuard no_grad;
    auto src = model->named_parameters(true);
    auto dst = copy->named_parameters(true);
    for (auto& item : src) dst[item.key()].copy_(item.value().detach().cpu());
    auto src_b = model->named_buffers(true);
    auto dst_b = copy->named_buffers(true);
    for (auto& item : src_b)
      dst_b[item.key()].copy_(item.value().detach().cpu());
  }
  copy->to(torch::kFloat32);
  torch::serialize::OutputArchive archive;
  archive.write(kConfigKey, c10::IValue(model->config().ToString()));
  archive.write(kMetadataKey, c10::IValue(metadata));
  copy->save(archive);
  std::ostringstream stream;
  archive.save_to(stream);
  const std::string bytes = stream.str();
  WriteFileAtomic(path, bytes);
  ModelInfo info;
  info.path = path;
  info.hash = Fnv1a64Hex(bytes);
  info.config = model->config();
  info.metadata = metadata;
  return info;
}

RegNetModel LoadModel(const std::string& path, const torch::Device& device,
                      ModelInfo* info) {
  const std::string bytes = ReadFile(path);
  torch::serialize::InputArchive archive;
  LoadArchive(bytes, path, &archive);
  ModelInfo read = InfoFromArchive(archive, bytes, path);
  RegNetModel model(read.config);
  try {
    model->load(archive);
  } catch (const std::exception& e) {
    REGNET_THROW() << path
                   << ": model parameters do not match its configuration '"
                   << read.config.name << "' (" << e.what() << ")";
  }
  model->to(device);
  if (info) *info = read;
  return model;
}

torch::Tensor ResizeMap(const torch::Tensor& map, int height, int width,
                        bool depth) {
  const int64_t h = map.size(2), w = map.size(3);
  if (h == height && w == width) return map;
  if (h % height == 0 && w % width == 0) {
    const int64_t fy = h / height, fx = w / width;
    const auto pool = F::AvgPool2dFuncOptions({fy, fx});
    if (!depth) return F::avg_pool2d(map, pool);
    const torch::Tensor valid = (map > 0).to(map.dtype());
    const torch::Tensor sum = F::avg_pool2d(map * valid, pool);
    const torch::Tensor count = F::avg_pool2d(valid, pool);
    return torch::where(count > 0, sum / count.clamp_min(1e-12),
                        torch::zeros_like(sum));
  }
  auto opts =
      F::InterpolateFuncOptions().size(std::vector<int64_t>{height, width});
  if (depth) return F::interpolate(map, opts.mode(torch::kNearest));
  // Antialiased when shrinking by a non-integer factor (DeMoN's 640x480 ->
  // 256x192).
  const bool shrink = height < h || width < w;
  return F::interpolate(
      map, opts.mode(torch::kBilinear).align_corners(false).antialias(shrink));
}

PairBatch MakePairBatch(const std::vector<const ImagePair*>& pairs, int width,
                        int height, const torch::Device& device,
                        torch::Dtype dtype) {
  REGNET_CHECK(!pairs.empty()) << "MakePairBatch: no pairs";
  PairBatch batch;
  std::vector<torch::Tensor> im0, im1, d0, k0, k1, poses;
  const auto f32 = torch::TensorOptions().dtype(torch::kFloat32);
  auto image_tensor = [&](const ImageRgb8& image, const std::string& what) {
    REGNET_CHECK(!image.empty() && image.channels() == 3)
        << what << ": expected a non-empty RGB image, got " << image.width()
        << "x" << image.height() << "x" << image.channels();
    torch::Tensor t =
        torch::from_blob(const_cast<uint8_t*>(image.data()),
                         {image.height(), image.width(), 3}, torch::kUInt8)
            .permute({2, 0, 1})
            .unsqueeze(0)
            .to(torch::kFloat32)
            .div(255.0);
    return ResizeMap(t, height, width, false);
  };
  auto camera_tensor = [&](const PinholeCamera& c) {
    return torch::tensor({c.fx, c.skew, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0},
                         torch::kFloat64)
        .view({1, 3, 3});
  };
  for (const ImagePair* p : pairs) {
    im0.push_back(image_tensor(p->v0.image, "pair '" + p->name + "' v0"));
    im1.push_back(image_tensor(p->v1.image, "pair '" + p->name + "' v1"));
    const double sx0 = double(width) / p->v0.image.width();
    const double sy0 = double(height) / p->v0.image.height();
    const double sx1 = double(width) / p->v1.image.width();
    const double sy1 = double(height) / p->v1.image.height();
    batch.scale_x.push_back(sx0);
    batch.scale_y.push_back(sy0);
    if (!p->v0.depth.empty()) {
      const ImageF& d = p->v0.depth;
      torch::Tensor t = torch::from_blob(const_cast<float*>(d.data()),
                                         {1, 1, d.height(), d.width()}, f32)
                            .clone();
      t = torch::where(torch::isfinite(t) & (t > 0), t, torch::zeros_like(t));
      d0.push_back(ResizeMap(t, height, width, true));
    } else {
      d0.push_back(torch::zeros({1, 1, height, width}, f32));
    }
    k0.push_back(camera_tensor(p->v0.camera.Scaled(sx0, sy0)));
    k1.push_back(camera_tensor(p->v1.camera.Scaled(sx1, sy1)));
    const Rigid3d gt = p->cam1_from_cam0();
    const Eigen::Matrix4d m = gt.ToMatrix();
    std::vector<double> v(16);
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) v[r * 4 + c] = m(r, c);
    poses.push_back(torch::tensor(v, torch::kFloat64).view({1, 4, 4}));
  }
  const auto opts = torch::TensorOptions().dtype(dtype).device(device);
  batch.image0 = torch::cat(im0).to(opts);
  batch.image1 = torch::cat(im1).to(opts);
  batch.depth0 = torch::cat(d0).to(opts);
  batch.K0 = torch::cat(k0).to(opts);
  batch.K1 = torch::cat(k1).to(opts);
  batch.pose_gt = torch::cat(poses).to(opts);
  return batch;
}

}  // namespace regnet

namespace regnet {

PipelineOutput RunPipeline(RegNetModel& model, const PairBatch& batch,
                           const torch::Tensor& init,
                           const PipelineOptions& options) {
  const NetworkConfig& config = model->config();
  const int num_levels = options.num_levels;
  const bool mono = options.mono;
  REGNET_CHECK(num_levels >= 1 && num_levels <= 4)
      << "RunPipeline: 1..4 levels, got " << num_levels;
  REGNET_CHECK(!options.learned_jacobian || config.has_jpn())
      << "model config '" << config.name
      << "' has no Jacobian Prediction Network (trained with the numerical "
         "Jacobian)";
  options.solver.Check();
  const int64_t b = batch.image0.size(0);
  const std::vector<torch::Tensor> features =
      model->fln()->forward(torch::cat({batch.image0, batch.image1}));
  const int h3 = config.LevelHeight(3), w3 = config.LevelWidth(3);
  PipelineOutput out;
  DepthBasisOutput basis;
  if (mono) {
    basis = model->depth()->forward(batch.image0);
    out.depth_init = DepthFromBasis(basis.bases, basis.weights);
  } else {
    out.depth_init = ResizeMap(batch.depth0, h3, w3, true);
  }
  std::unique_ptr<LearnedJacobian> jacobian;
  if (options.learned_jacobian) {
    jacobian = std::make_unique<LearnedJacobian>(
        model->jpn(), config.jacobian_mode, config.jpn_residual);
  }
  NumericalJacobian jpn_base;
  std::vector<LmLevel> levels;
  for (int l = 0; l < num_levels; ++l) {
    const int wl = config.LevelWidth(l), hl = config.LevelHeight(l);
    LmLevel level;
    level.f1 = features[l].slice(0, 0, b);
    level.f2 = features[l].slice(0, b, 2 * b);
    const double sx = double(wl) / config.input_width;
    const double sy = double(hl) / config.input_height;
    level.K0 = tg::ScaleIntrinsics(batch.K0, sx, sy);
    level.K1 = tg::ScaleIntrinsics(batch.K1, sx, sy);
    if (mono && l == 3) {
      level.depth_bases = basis.bases;
      level.depth_weights = basis.weights;
    } else if (mono) {
      level.depth = ResizeMap(out.depth_init, hl, wl, true);
    } else {
      level.depth = ResizeMap(batch.depth0, hl, wl, true);
    }
    level.jacobian = nullptr;  // the solver's fast numerical path
    if (l == 0 && jacobian) {
      level.jacobian = jacobian.get();
    } else if (l == 0 && config.has_jpn()) {
      // `regnet-nj`: the JPN's own numerical base, so that `regnet` and
      // `regnet-nj` differ by the learned correction only (the fast path's
      // replicated differences differ within 1.5 pixels of f2's border, which
      // at level 0 is most of the image).
      level.jacobian = &jpn_base;
    }
    levels.push_back(level);
  }

  // One SolveLm per level so that each level gets its own damping mode and the
  // pose entering it can be cut from the graph. The summaries are merged into
  // one per pair: the initial cost at the finest level, every level's
  // iterations, the last level's termination.
  std::vector<RegistrationSummary> merged(b);
  {
    torch::NoGradGuard no_grad;
    torch::Tensor cost, num_valid;
    EvaluateCost(levels.back(), init, options.solver, &cost, &num_valid);
    const torch::Tensor c = cost.to(torch::kCPU, torch::kDouble).contiguous();
    for (int64_t k = 0; k < b; ++k)
      merged[k].initial_cost = c[k].item<double>();
  }
  torch::Tensor pose = init;
  for (int l = 0; l < num_levels; ++l) {
    RegistrationOptions ro = options.solver;
    if (l >= 1 && options.adaptive_fine_levels) ro.adaptive_lambda = true;
    if (l >= 1 && options.detach_between_levels) pose = pose.detach();
    LmLevel level = levels[l];
    const LmOutput lm = SolveLm({level}, pose, ro);
    pose = lm.cam1_from_cam0;
    out.lm.level_poses.push_back(pose);
    for (int64_t k = 0; k < b; ++k) {
      const RegistrationSummary& s = lm.summaries[k];
      RegistrationSummary& m = merged[k];
      m.num_iterations += s.num_iterations;
      for (IterationRecord r : s.iterations) {
        r.level = l;
        m.iterations.push_back(r);
      }
      m.final_cost = s.final_cost;
      if (s.termination == TerminationType::kTooFewValidPixels) {
        // The pose is kept and the finer levels go on from it.
        m.message += (m.message.empty() ? "" : "; ") + s.message;
      }
      m.termination = s.termination;
    }
    if (l + 1 == num_levels) {
      out.lm.depth_weights = lm.depth_weights;
      out.lm.depth = lm.depth;
    }
  }
  out.lm.cam1_from_cam0 = pose;
  out.lm.summaries = std::move(merged);
  if (mono && num_levels == 4 && out.lm.depth_weights.defined()) {
    out.depth_final = DepthFromBasis(basis.bases, out.lm.depth_weights);
  } else {
    out.depth_final = out.depth_init;
  }
  return out;
}

}  // namespace regnet
