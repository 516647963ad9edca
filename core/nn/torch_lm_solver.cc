#include "core/nn/torch_lm_solver.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <ATen/core/grad_mode.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/nn/torch_geometry.h"
#include "core/solver/lm_strategy.h"
#include "core/util/check.h"

namespace regnet {

// ---------------------------------------------------------------------------
// The batched LibTorch solver (paper Eq. 3-5): SolveLm and its helpers.

namespace {

at::Tensor LevelDepth(const LmLevel& level, const at::Tensor& weights) {
  if (weights.defined()) {
    REGNET_CHECK(level.depth_bases.defined())
        << "depth weights given for a level without depth bases";
    return DepthFromBasis(level.depth_bases, weights);
  }
  if (level.depth.defined()) return level.depth;
  REGNET_CHECK(level.depth_bases.defined() && level.depth_weights.defined())
      << "an LM level needs a depth map or depth bases with weights";
  return DepthFromBasis(level.depth_bases, level.depth_weights);
}

void CheckLevel(const LmLevel& level) {
  REGNET_CHECK(level.f1.defined() && level.f2.defined() &&
               level.f1.dim() == 4 && level.f2.dim() == 4 &&
               level.f1.size(0) == level.f2.size(0) &&
               level.f1.size(1) == level.f2.size(1))
      << "LM level features must be [B,C,H,W] with equal B and C, got f1 "
      << (level.f1.defined() ? level.f1.sizes() : at::IntArrayRef{}) << ", f2 "
      << (level.f2.defined() ? level.f2.sizes() : at::IntArrayRef{});
  REGNET_CHECK(level.K0.defined() && level.K1.defined())
      << "LM level needs intrinsics K0 and K1";
}

}  // namespace

at::Tensor DampedStep(const at::Tensor& hessian, const at::Tensor& gradient,
                      const at::Tensor& lambda, const at::Tensor& ok,
                      DampingType damping) {
  const at::Tensor h = hessian.to(at::kDouble);
  const at::Tensor g = gradient.to(at::kDouble);
  const int64_t p = h.size(1);
  const at::Tensor eye = at::eye(p, h.options()).unsqueeze(0);
  const at::Tensor diag = at::diagonal(h, 0, 1, 2);  // [B,P]
  const at::Tensor lam = lambda.to(at::kDouble).view({-1, 1, 1});
  const at::Tensor d =
      damping == DampingType::kIdentity ? eye : at::diag_embed(diag);
  const at::Tensor reg = (diag.detach().sum(1) / p * kLmRelativeRegularizer +
                          kLmAbsoluteRegularizer)
                             .view({-1, 1, 1}) *
                         eye;
  const at::Tensor a = h + lam * d + reg;
  const at::Tensor x = at::linalg_solve(a, g.unsqueeze(-1)).squeeze(-1);
  const at::Tensor step = at::where(ok.view({-1, 1}), -x, at::zeros_like(x));
  return step.to(hessian.scalar_type());
}

namespace {

struct Evaluation {
  at::Tensor cost, num_valid, residual, valid;
  at::Tensor df2_duv;  // [B,H,W,C,2] when asked for (numerical_gradient)
  WarpState state;
};

// The warp, residual and cost at a pose. `numerical_gradient` also samples the
// Eq. 7 gradient of f2 in the same grid_sample
// (FeaturesWithCentralDifferences).
Evaluation EvaluateResidual(const LmLevel& level, const at::Tensor& pose,
                            const RegistrationOptions& options,
                            const at::Tensor& weights, bool derivatives,
                            bool numerical_gradient = false) {
  CheckLevel(level);
  const at::Tensor depth = LevelDepth(level, weights);
  tg::WarpOptions wo;
  wo.min_z = options.min_z;
  wo.derivatives = derivatives;
  const tg::WarpResult warp = tg::WarpDepthMap(
      depth, pose.to(depth.scalar_type()), level.K0.to(depth.scalar_type()),
      level.K1.to(depth.scalar_type()), level.f2.size(3), level.f2.size(2), wo);
  const at::Tensor uv = warp.uv.to(level.f2.scalar_type());
  Evaluation e;
  at::Tensor f2w;
  if (numerical_gradient) {
    const int64_t c = level.f2.size(1);
    const at::Tensor s =
        tg::SampleBilinear(FeaturesWithCentralDifferences(level.f2), uv);
    f2w = s.narrow(1, 0, c);
    e.df2_duv = at::stack({s.narrow(1, c, c), s.narrow(1, 2 * c, c)}, -1)
                    .permute({0, 2, 3, 1, 4});
  } else {
    f2w = tg::SampleBilinear(level.f2, uv);
  }
  e.valid = warp.valid;
  const at::Tensor validf = warp.valid.to(level.f1.scalar_type());
  e.residual = (level.f1 - f2w) * validf;
  e.num_valid = warp.valid.sum({1, 2, 3});
  const at::Tensor n = at::clamp_min(e.num_valid, 1).to(level.f1.scalar_type());
  e.cost = (e.residual * e.residual).sum({1, 2, 3}) / n;
  WarpState& s = e.state;
  s.f1 = level.f1;
  s.f2 = level.f2;
  s.f2_warped = f2w;
  s.valid = warp.valid;
  s.uv = warp.uv;
  s.duv_ddelta = warp.duv_ddelta;
  s.duv_ddepth = warp.duv_ddepth;
  s.depth = depth;
  s.K0 = level.K0;
  s.K1 = level.K1;
  s.cam1_from_cam0 = pose;
  return e;
}

}  // namespace

void EvaluateCost(const LmLevel& level, const at::Tensor& pose,
                  const RegistrationOptions& options, at::Tensor* cost,
                  at::Tensor* num_valid, const at::Tensor& weights) {
  Evaluation e = EvaluateResidual(level, pose, options, weights, false);
  *cost = e.cost;
  *num_valid = e.num_valid;
}

namespace {

// The sums of NormalEquations for P = 6 without autograd: per batch element
// one pass over the valid pixels' rows of J, one float sum per entry in row
// order, as the matrix product of the masked J takes them (masked rows add
// exact zeros).
template <typename T>
void SumPoseNormalEquations(const at::Tensor& jacobian, const at::Tensor& valid,
                            const at::Tensor& residual, at::Tensor* hessian,
                            at::Tensor* gradient) {
  constexpr int kP = 6;
  const int64_t batch = jacobian.size(0), h = jacobian.size(1),
                w = jacobian.size(2), c = jacobian.size(3);
  *hessian = at::empty({batch, kP, kP}, jacobian.options());
  *gradient = at::empty({batch, kP}, jacobian.options());
  const T* j = jacobian.data_ptr<T>();
  const T* r = residual.data_ptr<T>();
  const bool* v = valid.data_ptr<bool>();
  const auto js = jacobian.strides(), rs = residual.strides(),
             vs = valid.strides();
  T* hs = hessian->data_ptr<T>();
  T* gs = gradient->data_ptr<T>();
  at::parallel_for(0, batch, 16, [&](int64_t b0, int64_t b1) {
    for (int64_t b = b0; b < b1; ++b) {
      T hu[kP * (kP + 1) / 2] = {};  // upper triangle, row by row
      T g[kP] = {};
      for (int64_t y = 0; y < h; ++y) {
        for (int64_t x = 0; x < w; ++x) {
          if (!v[b * vs[0] + y * vs[2] + x * vs[3]]) continue;
          for (int64_t k = 0; k < c; ++k) {
            const T* row = j + b * js[0] + y * js[1] + x * js[2] + k * js[3];
            T jr[kP];
            for (int a = 0; a < kP; ++a) jr[a] = row[a * js[4]];
            const T rk = r[b * rs[0] + k * rs[1] + y * rs[2] + x * rs[3]];
            int e = 0;
            for (int a = 0; a < kP; ++a) {
              for (int q = a; q < kP; ++q) hu[e++] += jr[a] * jr[q];
              g[a] += jr[a] * rk;
            }
          }
        }
      }
      T* hb = hs + b * kP * kP;
      int e = 0;
      for (int a = 0; a < kP; ++a) {
        for (int q = a; q < kP; ++q, ++e)
          hb[a * kP + q] = hb[q * kP + a] = hu[e];
        gs[b * kP + a] = g[a];
      }
    }
  });
}

}  // namespace

void NormalEquations(const at::Tensor& jacobian, const at::Tensor& valid,
                     const at::Tensor& residual, const at::Tensor& num_valid,
                     at::Tensor* hessian, at::Tensor* gradient) {
  const int64_t b = jacobian.size(0), p = jacobian.size(4);
  const at::Tensor rt = residual.to(jacobian.scalar_type());
  at::Tensor h, g;
  if (!at::GradMode::is_enabled() && jacobian.device().is_cpu() && p == 6 &&
      valid.scalar_type() == at::kBool) {
    AT_DISPATCH_FLOATING_TYPES(jacobian.scalar_type(), "NormalEquations", [&] {
      SumPoseNormalEquations<scalar_t>(jacobian, valid, rt, &h, &g);
    });
  } else {
    // A finite Jacobian on invalid pixels is the source's contract; the mask
    // zeroes their rows.
    const at::Tensor mask = valid.permute({0, 2, 3, 1})
                                .unsqueeze(-1)
                                .to(jacobian.scalar_type());  // [B,H,W,1,1]
    const at::Tensor jf = (jacobian * mask).reshape({b, -1, p});
    const at::Tensor rf = rt.permute({0, 2, 3, 1}).reshape({b, -1, 1});
    h = at::matmul(jf.transpose(1, 2), jf);
    g = at::matmul(jf.transpose(1, 2), rf).squeeze(-1);
  }
  const at::Tensor n = at::clamp_min(num_valid, 1).to(jacobian.scalar_type());
  *hessian = h / n.view({b, 1, 1});
  *gradient = g / n.view({b, 1});
}

LmStep EvaluateLmStep(const LmLevel& level, const at::Tensor& pose,
                      const at::Tensor& lambda,
                      const RegistrationOptions& options,
                      bool with_depth_weights, const at::Tensor& weights_in) {
  at::Tensor weights = weights_in;
  if (with_depth_weights && !weights.defined()) weights = level.depth_weights;
  REGNET_CHECK(!with_depth_weights ||
               (weights.defined() && level.depth_bases.defined()))
      << "joint depth-weight refinement needs depth bases and weights";
  // nullptr = the numerical Jacobian through the one-sample fast path; the
  // depth Jacobian (Eq. 6) always uses the numerical f2 gradient.
  const bool numerical_gradient =
      level.jacobian == nullptr || with_depth_weights;
  Evaluation e =
      EvaluateResidual(level, pose, options, weights, true, numerical_gradient);
  LmStep out;
  out.state = e.state;
  out.state.level = level.index;
  out.cost = e.cost;
  out.num_valid = e.num_valid;
  out.residual = e.residual;

  const WarpState& s = out.state;
  const at::Tensor df2_duv = e.df2_duv;
  at::Tensor j = level.jacobian != nullptr
                     ? level.jacobian->PoseJacobian(s)
                     : ChainPoseJacobian(df2_duv, s.duv_ddelta);
  const int64_t b = level.f1.size(0), c = level.f1.size(1),
                h = level.f1.size(2), w = level.f1.size(3);
  REGNET_CHECK(j.dim() == 5 && j.size(0) == b && j.size(1) == h &&
               j.size(2) == w && j.size(3) == c && j.size(4) == 6)
      << "Jacobian source '"
      << (level.jacobian ? level.jacobian->Name() : std::string("numerical"))
      << "' returned " << j.sizes() << ", expected [" << b << "," << h << ","
      << w << "," << c << ",6]";
  if (with_depth_weights) {
    j = at::cat(
        {j.to(df2_duv.scalar_type()),
         DepthBasisJacobian(df2_duv, s.duv_ddepth, level.depth_bases, weights)},
        -1);
  }
  NormalEquations(j, e.valid, e.residual, e.num_valid, &out.hessian,
                  &out.gradient);
  const at::Tensor ok = e.num_valid >= options.min_valid_pixels;
  out.step = DampedStep(out.hessian, out.gradient, lambda, ok, options.damping);
  return out;
}

LmStep EvaluateLmStep(const LmLevel& level, const at::Tensor& pose,
                      double lambda, const RegistrationOptions& options,
                      bool with_depth_weights, const at::Tensor& weights) {
  const at::Tensor lam = at::full({level.f1.size(0)}, lambda,
                                  level.f1.options().dtype(at::kDouble));
  return EvaluateLmStep(level, pose, lam, options, with_depth_weights, weights);
}

namespace {

std::vector<double> ToHost(const at::Tensor& t) {
  const at::Tensor c =
      t.detach().to(at::kCPU, at::kDouble).contiguous().view({-1});
  return std::vector<double>(c.data_ptr<double>(),
                             c.data_ptr<double>() + c.numel());
}

at::Tensor HostBool(std::vector<char> v, const at::TensorOptions& like) {
  static_assert(sizeof(bool) == sizeof(char), "bool must be one byte");
  return at::from_blob(v.data(), {static_cast<int64_t>(v.size())}, at::kBool)
      .clone()
      .to(like.device());
}

at::Tensor SelectRows(const at::Tensor& cond, const at::Tensor& a,
                      const at::Tensor& b) {
  std::vector<int64_t> shape(a.dim(), 1);
  shape[0] = -1;
  return at::where(cond.view(shape), a, b);
}

// The damping of each batch element's next step, [B] double on `like`'s
// device.
at::Tensor LambdaTensor(const std::vector<LmStrategy>& strategies,
                        const at::TensorOptions& like) {
  std::vector<double> lambda(strategies.size());
  for (size_t b = 0; b < strategies.size(); ++b)
    lambda[b] = strategies[b].lambda();
  return at::from_blob(lambda.data(), {static_cast<int64_t>(lambda.size())},
                       at::kDouble)
      .clone()
      .to(like.device());
}

// Ends the registration of a pair whose warp leaves too few valid pixels (the
// pose is kept).
void StopTooFewValidPixels(int level, int iteration, const char* what,
                           int num_valid, int min_valid_pixels,
                           RegistrationSummary* s) {
  s->termination = TerminationType::kTooFewValidPixels;
  char msg[160];
  std::snprintf(msg, sizeof(msg),
                "level %d iteration %d: %s%d valid pixels < %d", level,
                iteration, what, num_valid, min_valid_pixels);
  s->message = msg;
}

// What SolveLm carries from level to level.
struct BatchState {
  at::Tensor pose;     // [B,4,4]
  at::Tensor weights;  // depth weights being refined (last level)
  // Per batch element: not stopped by too few valid pixels.
  std::vector<char> active;
  std::vector<RegistrationSummary> summaries;
};

// The LM iterations of one level. Per batch element an LmStrategy
// (core/solver/lm_strategy.h) judges each step, moves lambda and tests
// convergence on the host, from the costs the trace brings there anyway; the
// damped solves stay batched tensor operations (differentiable). Returns, per
// element, whether the level converged.
std::vector<char> SolveLmLevel(const LmLevel& level, bool with_w,
                               int iterations,
                               const RegistrationOptions& options,
                               const LmStep* first, BatchState* st) {
  const int64_t batch = static_cast<int64_t>(st->active.size());
  const int li = level.index;
  const at::TensorOptions dev = level.f1.options();
  std::vector<LmStrategy> strategies(batch, LmStrategy(options));
  std::vector<char> converged(batch, 0);
  at::Tensor lambda = LambdaTensor(strategies, dev);
  LmStep cur = first != nullptr ? *first
                                : EvaluateLmStep(level, st->pose, lambda,
                                                 options, with_w, st->weights);
  const std::vector<double> n0 = ToHost(cur.num_valid);
  for (int64_t b = 0; b < batch; ++b) {
    if (st->active[b] && n0[b] < options.min_valid_pixels) {
      st->active[b] = 0;
      StopTooFewValidPixels(li, 0, "", static_cast<int>(n0[b]),
                            options.min_valid_pixels, &st->summaries[b]);
    }
  }

  for (int it = 0; it < iterations; ++it) {
    std::vector<char> go(batch);
    bool any = false;
    for (int64_t b = 0; b < batch; ++b) {
      go[b] = st->active[b] && !converged[b];
      any = any || go[b];
    }
    if (!any) break;
    const at::Tensor go_t = HostBool(go, dev);
    const at::Tensor step =
        SelectRows(go_t, cur.step, at::zeros_like(cur.step));
    const at::Tensor new_pose = tg::PerturbLeft(
        step.narrow(1, 0, 6).to(st->pose.scalar_type()), st->pose);
    at::Tensor new_weights;
    if (with_w) {
      new_weights =
          st->weights +
          step.narrow(1, 6, step.size(1) - 6).to(st->weights.scalar_type());
    }
    // The last iteration of a level needs only the candidate's cost.
    const bool need_step = it + 1 < iterations;
    LmStep cand;
    if (need_step) {
      cand =
          EvaluateLmStep(level, new_pose, lambda, options, with_w, new_weights);
    } else {
      EvaluateCost(level, new_pose, options, &cand.cost, &cand.num_valid,
                   with_w ? new_weights : at::Tensor());
    }
    const std::vector<double> h_cost = ToHost(cur.cost),
                              h_new = ToHost(cand.cost),
                              h_norm = ToHost(at::norm(
                                  step.detach().to(at::kDouble), 2, {1})),
                              h_n = ToHost(cand.num_valid);
    std::vector<char> accepted(batch, 0);
    for (int64_t b = 0; b < batch; ++b) {
      if (!go[b]) continue;
      const double step_lambda = strategies[b].lambda();
      const int num_valid = static_cast<int>(h_n[b]);
      const LmStepVerdict verdict =
          strategies[b].Update(h_cost[b], h_new[b], num_valid, h_norm[b]);
      accepted[b] = verdict.accepted;
      converged[b] = verdict.converged;
      RegistrationSummary& s = st->summaries[b];
      ++s.num_iterations;
      if (options.record_iterations) {
        IterationRecord r;
        r.level = li;
        r.iteration = it;
        r.cost = h_cost[b];
        r.new_cost = verdict.accepted ? h_new[b] : h_cost[b];
        r.lambda = step_lambda;
        r.step_norm = h_norm[b];
        r.num_valid = num_valid;
        r.accepted = verdict.accepted;
        s.iterations.push_back(r);
      }
      if (verdict.too_few_valid_pixels) {
        st->active[b] = 0;
        StopTooFewValidPixels(li, it, "the step leaves ", num_valid,
                              options.min_valid_pixels, &s);
      }
    }
    // Move accepted elements to the candidate.
    const at::Tensor accept = HostBool(accepted, dev);
    st->pose = SelectRows(accept, new_pose, st->pose);
    if (with_w) st->weights = SelectRows(accept, new_weights, st->weights);
    cur.cost = SelectRows(accept, cand.cost, cur.cost);
    cur.num_valid = SelectRows(accept, cand.num_valid, cur.num_valid);
    lambda = LambdaTensor(strategies, dev);
    if (need_step) {
      cur.hessian = SelectRows(accept, cand.hessian, cur.hessian);
      cur.gradient = SelectRows(accept, cand.gradient, cur.gradient);
      cur.step = DampedStep(cur.hessian, cur.gradient, lambda,
                            cur.num_valid >= options.min_valid_pixels,
                            options.damping);
    }
  }
  // The final cost of the level at each element's pose.
  const std::vector<double> fc = ToHost(cur.cost);
  for (int64_t b = 0; b < batch; ++b) {
    if (st->active[b]) st->summaries[b].final_cost = fc[b];
  }
  return converged;
}

}  // namespace

LmOutput SolveLm(const std::vector<LmLevel>& levels, const at::Tensor& init,
                 const RegistrationOptions& options, const LmStep* first) {
  options.Check();
  REGNET_CHECK(!levels.empty()) << "SolveLm needs at least one level";
  REGNET_CHECK(init.dim() == 3 && init.size(1) == 4 && init.size(2) == 4 &&
               init.size(0) == levels[0].f1.size(0))
      << "SolveLm: init must be [B,4,4] with B = " << levels[0].f1.size(0)
      << ", got " << init.sizes();
  REGNET_CHECK(first == nullptr ||
               (first->cost.defined() && first->num_valid.defined() &&
                first->hessian.defined() && first->gradient.defined() &&
                first->step.defined() && first->step.size(0) == init.size(0) &&
                first->step.size(1) == 6))
      << "SolveLm: the first step must be EvaluateLmStep of the first level "
         "at init (pose unknowns only)";
  if (options.num_threads > 0) at::set_num_threads(options.num_threads);
  at::AutoGradMode grad_mode(options.differentiable &&
                             at::GradMode::is_enabled());
  const int64_t batch = init.size(0);

  LmOutput out;
  BatchState st;
  st.pose = init;
  st.active.assign(batch, 1);
  st.summaries.resize(batch);
  // Initial cost at the finest level, for the summary (the first step's when
  // that is the only level).
  {
    at::NoGradGuard no_grad;
    at::Tensor c, n;
    if (first != nullptr && levels.size() == 1) {
      c = first->cost;
    } else {
      EvaluateCost(levels.back(), init, options, &c, &n);
    }
    const std::vector<double> ch = ToHost(c);
    for (int64_t b = 0; b < batch; ++b) st.summaries[b].initial_cost = ch[b];
  }

  for (size_t li = 0; li < levels.size(); ++li) {
    LmLevel level = levels[li];
    level.index = static_cast<int>(li);
    const bool last = li + 1 == levels.size();
    const bool with_w = last && options.refine_depth_weights &&
                        level.depth_bases.defined() &&
                        level.depth_weights.defined();
    if (with_w) st.weights = level.depth_weights;
    REGNET_CHECK(first == nullptr || li > 0 || !with_w)
        << "SolveLm: a given first step has no depth-weight unknowns";
    const int iterations =
        level.iterations >= 0 ? level.iterations : options.iterations_per_level;
    const std::vector<char> converged = SolveLmLevel(
        level, with_w, iterations, options, li == 0 ? first : nullptr, &st);
    out.level_poses.push_back(st.pose);
    if (last) {
      for (int64_t b = 0; b < batch; ++b) {
        if (st.active[b]) {
          st.summaries[b].termination = converged[b]
                                            ? TerminationType::kConverged
                                            : TerminationType::kMaxIterations;
        }
      }
      out.depth = LevelDepth(level, with_w ? st.weights : at::Tensor());
    }
  }
  // Pairs stopped early: their final cost at the finest level at the kept pose.
  if (std::find(st.active.begin(), st.active.end(), 0) != st.active.end()) {
    at::NoGradGuard no_grad;
    at::Tensor c, n;
    EvaluateCost(levels.back(), st.pose, options, &c, &n,
                 st.weights.defined() ? st.weights : at::Tensor());
    const std::vector<double> ch = ToHost(c);
    for (int64_t b = 0; b < batch; ++b)
      if (!st.active[b]) st.summaries[b].final_cost = ch[b];
  }
  out.cam1_from_cam0 = st.pose;
  out.depth_weights = st.weights;
  out.summaries = std::move(st.summaries);
  return out;
}

// ---------------------------------------------------------------------------
// The conventional photometric problem (torch-free API).

LmLevel RepeatLevel(const LmLevel& level, int64_t batch) {
  LmLevel out = level;
  out.f1 = level.f1.expand({batch, -1, -1, -1});
  out.f2 = level.f2.expand({batch, -1, -1, -1});
  out.depth = level.depth.expand({batch, -1, -1, -1});
  out.K0 = level.K0.expand({batch, -1, -1});
  out.K1 = level.K1.expand({batch, -1, -1});
  return out;
}

std::vector<CostAndStep> ToCostAndSteps(const LmStep& step,
                                        int min_valid_pixels) {
  const std::vector<double> cost = ToHost(step.cost),
                            n = ToHost(step.num_valid), st = ToHost(step.step),
                            h = ToHost(step.hessian), g = ToHost(step.gradient);
  std::vector<CostAndStep> out(cost.size());
  for (size_t i = 0; i < out.size(); ++i) {
    CostAndStep& c = out[i];
    c.num_valid = static_cast<int>(n[i]);
    c.valid = c.num_valid >= min_valid_pixels;
    if (!c.valid) continue;
    c.cost = cost[i];
    for (int r = 0; r < 6; ++r) {
      c.step(r) = st[i * 6 + r];
      c.gradient(r) = g[i * 6 + r];
      for (int k = 0; k < 6; ++k) c.hessian(r, k) = h[i * 36 + r * 6 + k];
    }
  }
  return out;
}

}  // namespace regnet
