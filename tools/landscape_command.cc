// `regnet landscape`: slices of the registration energy around the ground-truth
// pose (cost heat map and surface, the LM step field per Jacobian kind, the
// convergence basin), plus the raw grids as CSV.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "core/eval/metrics.h"
#include "core/geometry/se3.h"
#include "core/methods/composed_method.h"
#include "core/methods/learned_library.h"
#include "core/methods/learned_methods.h"
#include "core/methods/registration_method.h"
#include "core/nn/model_problem.h"
#include "core/nn/regnet_model.h"
#include "core/solver/photometric_problem.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "core/util/string_util.h"
#include "loaders/io/dataset.h"
#include "tools/command_util.h"
#include "tools/commands.h"
#include "tools/register_command.h"
#include "viz/chart.h"
#include "viz/display.h"
#include "viz/figure.h"
#include "viz/landscape.h"
#include "viz/png.h"
#include "viz/surface.h"

namespace regnet {
namespace {

namespace fs = std::filesystem;

// "10deg" / "10" (degrees) / "0.1rad" for rotation axes; a plain number (depth
// units) for translation axes. Returns radians or depth units.
double ParseRange(const std::string& text, int axis) {
  std::string number = text;
  double scale = 1.0;
  auto strip = [&](const std::string& suffix) {
    if (number.size() > suffix.size() &&
        number.compare(number.size() - suffix.size(), suffix.size(), suffix) ==
            0) {
      number.resize(number.size() - suffix.size());
      return true;
    }
    return false;
  };
  const bool deg = strip("deg");
  const bool rad = !deg && strip("rad");
  REGNET_CHECK(IsRotationAxis(axis) || (!deg && !rad))
      << "--range '" << text << "' for translation axis " << PoseAxisName(axis)
      << " must be a plain number (depth units)";
  if (IsRotationAxis(axis) && !rad) scale = M_PI / 180.0;
  double value = 0.0;
  try {
    size_t used = 0;
    value = std::stod(number, &used);
    REGNET_CHECK(used == number.size()) << "";
  } catch (const std::exception&) {
    REGNET_THROW() << "--range: cannot read '" << text << "' as a number";
  }
  REGNET_CHECK(value > 0.0)
      << "--range values must be > 0, got '" << text << "'";
  return value * scale;
}

// Axis value as shown: degrees for rotations.
double Shown(int axis, double v) {
  return IsRotationAxis(axis) ? v * 180.0 / M_PI : v;
}
std::string AxisLabel(int axis) {
  return std::string(PoseAxisName(axis)) +
         (IsRotationAxis(axis) ? " (deg)" : "");
}

// The unit of a cost: the photometric cost is the mean squared residual of
// grey levels in [0, 1], the feature-metric cost that of the model's feature
// values.
std::string CostUnit(const std::string& cost_name) {
  return cost_name.rfind("photometric", 0) == 0 ? "(grey levels)^2"
                                                : "(feature units)^2";
}
std::string CostLabel(const std::string& cost_name) {
  return cost_name + " " + CostUnit(cost_name);
}

// A grid of values per cell as a heat-map image: x = axis 0, y = axis 1
// upwards.
ImageF GridImage(const LandscapeGridSpec& s,
                 const std::vector<double>& values) {
  ImageF image(s.grid, s.grid, 1);
  for (int j = 0; j < s.grid; ++j) {
    for (int i = 0; i < s.grid; ++i) {
      image.at(i, s.grid - 1 - j) =
          static_cast<float>(values[s.CellIndex(i, j)]);
    }
  }
  return image;
}

void SetAxes(const LandscapeGridSpec& s, ImagePanel* p) {
  p->x_label = AxisLabel(s.axes[0]);
  p->y_label = AxisLabel(s.axes[1]);
  p->x_min = Shown(s.axes[0], -s.half_ranges[0]);
  p->x_max = Shown(s.axes[0], s.half_ranges[0]);
  p->y_min = Shown(s.axes[1], -s.half_ranges[1]);
  p->y_max = Shown(s.axes[1], s.half_ranges[1]);
  p->nearest = true;
}

// A cross on the ground-truth cell (the centre of the image grid).
void AddGroundTruthMarker(const LandscapeGridSpec& s, ImagePanel* p) {
  const double c = s.grid / 2.0, r = std::max(0.8, s.grid / 40.0);
  p->overlay.push_back({c - r, c, c + r, c});
  p->overlay.push_back({c, c - r, c, c + r});
}

// Arrows of the projected LM steps from a subset of cells.
void AddStepArrows(const LandscapeSlice& slice, ImagePanel* p) {
  const LandscapeGridSpec& s = slice.spec;
  const auto steps = ProjectedSteps(slice);
  const int stride = std::max(1, (s.grid + 14) / 15);
  const double max_len = 0.95 * stride;
  for (int j = stride / 2; j < s.grid; j += stride) {
    for (int i = stride / 2; i < s.grid; i += stride) {
      const int cell = s.CellIndex(i, j);
      if (std::isnan(slice.cost[cell])) continue;
      double du = steps[cell][0], dv = -steps[cell][1];  // image y points down
      const double len = std::hypot(du, dv);
      if (len < 1e-9) continue;
      if (len > max_len) {
        du *= max_len / len;
        dv *= max_len / len;
      }
      const double x0 = i + 0.5, y0 = s.grid - 1 - j + 0.5;
      const double x1 = x0 + du, y1 = y0 + dv;
      p->overlay.push_back({x0, y0, x1, y1});
      const double head = 0.35 * std::hypot(du, dv);
      const double angle = std::atan2(dv, du);
      for (double side : {-1.0, 1.0}) {
        const double a = angle + M_PI + side * 0.45;
        p->overlay.push_back(
            {x1, y1, x1 + head * std::cos(a), y1 + head * std::sin(a)});
      }
    }
  }
}

// The command line of `regnet landscape`.
struct LandscapeCli {
  // How a TUM sequence is opened (the flags every data command shares).
  DatasetOptions dataset;
  // Formats, size and DPI of the figures (the flags every figure command
  // shares), parsed into `output`.
  FigureOutputFlags figure_flags;
  FigureOutputOptions output;
  std::string data, pair_name, axes = "rx,tz", range = "10deg,0.2",
                               jacobians = "numerical", model, out, size,
                               device = "cpu";
  // The method whose refining stage's problem is sliced and whose poses are
  // marked ("" = none), where it starts and its LM iterations per level.
  std::string method, init = "identity";
  int method_iters = 5;
  int grid = 41, level = 0, num_levels = 4, iterations = 5, threads = 2,
      batch = 256;
  double lambda = 1e-3, basin_max = 10.0;
  bool no_basin = false, fixed_lambda = false, adaptive_lambda = false,
       force = false, quiet = false;
  // Whether --lambda / --levels / --batch / --jacobian / --init / --iters were
  // given (the model's and the method's defaults differ).
  bool lambda_given = false, levels_given = false, batch_given = false,
       jacobian_given = false, init_given = false, iters_given = false;
};

// The stage of --method whose problem the landscape slices: B of "A+B", or
// the method itself.
std::string RefiningMethod(const std::string& method) {
  const size_t plus = method.find('+');
  return plus == std::string::npos ? method : method.substr(plus + 1);
}

// Whether the slice is a model's feature-metric cost: --model without
// --method, or a learned refining stage of --method.
bool SlicesModelCost(const LandscapeCli& c) {
  if (c.method.empty()) return !c.model.empty();
  return IsLearnedMethodName(RefiningMethod(c.method));
}

void AddLandscapeOptions(CLI::App* app, LandscapeCli* c) {
  app->add_option("DATA", c->data,
                  "DeMoN .h5 file, TUM directory or pair directory")
      ->required();
  app->add_option("--pair", c->pair_name, "the pair")->required();
  app->add_option("--axes", c->axes, "one or two of tx,ty,tz,rx,ry,rz")
      ->capture_default_str();
  app->add_option(
         "--range", c->range,
         "half-width per axis: rotations in degrees ('10deg', '10') or "
         "'0.1rad', translations in depth units; one value for all axes")
      ->capture_default_str();
  AddGridOption(*app, &c->grid,
                "cells per axis (odd: the ground truth is a cell)");
  app->add_option("--jacobian", c->jacobians,
                  "comma list of numerical, learned (default with --method "
                  "and a learned refining stage: that stage's own)")
      ->capture_default_str();
  app->add_option("--model", c->model,
                  "RegNet model file: the cost is the model's feature-metric "
                  "cost at --level (its 4 levels, 0 = coarsest = the JPN's "
                  "level); enables --jacobian learned. With --method: the "
                  "model of its learned stages, whose cost is the slice only "
                  "when the refining stage is learned");
  app->add_option("--device", c->device,
                  "with --model: LibTorch device (cpu, cuda, cuda:N)")
      ->capture_default_str();
  app->add_option("--level", c->level, "pyramid level to slice (0 = coarsest)")
      ->capture_default_str();
  app->add_option("--levels", c->num_levels,
                  "photometric pyramid levels built (not with --model)")
      ->capture_default_str();
  AddSizeOption(*app, &c->size,
                "working resolution WxH (default: stored; not with --model)");
  app->add_option("--lambda", c->lambda,
                  "LM damping of the step field and first step (default with "
                  "--model: the model's lm_lambda)")
      ->capture_default_str();
  AddIntOption(*app, "--iterations", &c->iterations,
               "basin: LM iterations from each cell", kItersRange);
  app->add_flag(
      "--fixed-lambda", c->fixed_lambda,
      "basin: take every step with constant damping (no acceptance test; the "
      "default with --model at level 0, as the learned methods solve)");
  app->add_flag("--adaptive-lambda", c->adaptive_lambda,
                "basin: accept a step only when it lowers the cost and adapt "
                "the damping (the default without --model)");
  app->add_option(
         "--basin-max", c->basin_max,
         "basin colour scale: reprojection error (% of width) at the top")
      ->capture_default_str();
  app->add_flag("--no-basin", c->no_basin, "skip the convergence basin");
  AddIntOption(*app, "--threads", &c->threads,
               "CPU threads of every stage (cost, steps, basin, reprojection "
               "errors; with --model LibTorch's intra-op threads)",
               kThreadsRange);
  app->add_flag("--quiet", c->quiet, "no progress bar");
  app->add_option("--batch", c->batch,
                  "poses per batched evaluation or solver call (bounds memory; "
                  "default with --model at level 0: all cells, up to 2048)")
      ->capture_default_str();
  app->add_option(
      "--method", c->method,
      "inspect a registration method: a direct method (conventional, regnet, "
      "regnet-nj, learned-feature) or a composition A+B whose refining stage "
      "B is one. The slice is then B's problem (conventional: the photometric "
      "cost; a learned B: the --model's feature-metric cost with B's own "
      "Jacobian, learned for regnet at level 0, else numerical, unless "
      "--jacobian says otherwise) and the basin is B's solver; the method "
      "runs once on the pair in RGB-D mode from --init, and the figures and "
      "poses.csv mark where B started (A's pose, or the initial pose when the "
      "composition did not trust A; an x) and the method's final pose (a "
      "square) beside the ground truth (+), each at its perturbation's "
      "components on the sliced axes (at the edge when outside the range); "
      "poses.csv also lists every stage's pose, the size of its perturbation "
      "off the slice and its reprojection error");
  app->add_option("--init", c->init,
                  "with --method: its initial pose, as `regnet register "
                  "--init` takes it (identity, distorted:A_DEG,B,SEED, "
                  "distorted:paper[,SEED], distorted:wide[,SEED])")
      ->capture_default_str();
  AddIntOption(*app, "--iters", &c->method_iters,
               "with --method: its LM iterations per pyramid level",
               kItersRange);
  app->add_option("--out", c->out, "output directory")->required();
}

// The slice's axes, ranges and grid from --axes, --range and --grid.
LandscapeGridSpec ParseGridSpec(const LandscapeCli& c) {
  LandscapeGridSpec spec;
  spec.axes.clear();
  spec.half_ranges.clear();
  for (const std::string& a : SplitList(c.axes))
    spec.axes.push_back(ParsePoseAxis(a));
  const auto ranges = SplitList(c.range);
  REGNET_CHECK(ranges.size() == 1 || ranges.size() == spec.axes.size())
      << "--range needs one value or one per axis, got '" << c.range << "'";
  for (size_t k = 0; k < spec.axes.size(); ++k) {
    spec.half_ranges.push_back(
        ParseRange(ranges[ranges.size() == 1 ? 0 : k], spec.axes[k]));
  }
  spec.grid = c.grid;
  spec.Check();
  return spec;
}

// The kinds of --jacobian, checked against the other options.
std::vector<std::string> ParseJacobianKinds(const LandscapeCli& c) {
  REGNET_CHECK(c.basin_max > 0.0) << "--basin-max must be > 0";
  REGNET_CHECK(c.batch >= 1) << "--batch must be >= 1, got " << c.batch;
  const std::vector<std::string> kinds = SplitList(c.jacobians);
  REGNET_CHECK(!kinds.empty()) << "--jacobian needs at least one kind";
  bool want_learned = false;
  for (const std::string& k : kinds) {
    REGNET_CHECK(k == "numerical" || k == "learned")
        << "--jacobian: unknown kind '" << k
        << "' (expected numerical, learned)";
    want_learned = want_learned || k == "learned";
  }
  const bool with_model = SlicesModelCost(c);
  REGNET_CHECK(with_model || !want_learned)
      << "--jacobian learned needs --model (a RegNet model with a Jacobian "
         "Prediction Network): the learned Jacobian belongs to the model's "
         "feature-metric cost; without --model the landscape is the "
         "photometric cost with the numerical Jacobian";
  REGNET_CHECK(!with_model || !c.levels_given)
      << "--levels does not apply with --model (the model has its own 4 "
         "feature levels; pick one with --level)";
  REGNET_CHECK(!with_model || c.size.empty())
      << "--size does not apply with --model (pairs are resized to the "
         "model's input size)";
  REGNET_CHECK(with_model || c.device == "cpu")
      << "--device applies to a model's cost only (--model without --method, "
         "or a learned refining stage of --method)";
  REGNET_CHECK(!(c.fixed_lambda && c.adaptive_lambda))
      << "--fixed-lambda and --adaptive-lambda exclude each other";
  return kinds;
}

// Checks --method, --init and --iters and, with a learned refining stage and
// no --jacobian, picks that stage's own Jacobian.
void CheckMethodOptions(LandscapeCli* c) {
  REGNET_CHECK(!c->method.empty() || (!c->init_given && !c->iters_given))
      << "--init and --iters apply to --method only";
  if (c->method.empty()) return;
  const std::string b = RefiningMethod(c->method);
  const bool composed = IsComposedMethodName(c->method);
  REGNET_CHECK(b == "conventional" || IsLearnedMethodName(b))
      << "--method " << c->method << ": the landscape slices the problem of "
      << (composed ? "its refining stage B" : "the method")
      << ", which must be a direct method (conventional, regnet, regnet-nj, "
         "learned-feature), not '"
      << b << "'";
  REGNET_CHECK(!IsLearnedMethodName(b) || !c->model.empty())
      << "--method " << c->method << ": " << b
      << " needs --model (its feature-metric cost is the slice)";
  ParseInit(c->init);
  if (IsLearnedMethodName(b) && !c->jacobian_given) {
    c->jacobians = b == "regnet" && c->level == ModelProblem::kLearnedLevel
                       ? "learned"
                       : "numerical";
  }
}

// Poses per model call: --batch, or at the model's level 0 (8 x 6 pixels, about
// 0.6 MB per pose with the JPN) all cells up to kMaxLevel0Batch, so that each
// LM iteration is one batched pass over the whole grid.
int ModelBatch(const LandscapeCli& c, int num_cells) {
  constexpr int kMaxLevel0Batch = 2048;
  if (c.batch_given || c.level != 0) return c.batch;
  return std::min(num_cells, kMaxLevel0Batch);
}

// The problem being sliced and what owns it.
struct LandscapeSetup {
  std::unique_ptr<PhotometricProblem> photometric;
  std::unique_ptr<ModelProblem> model;
  LandscapeProblem problem;
  // Damping of the step field and of the basin's first step.
  double lambda = 1e-3;
  // Whether the basin adapts lambda (the solver's mode).
  bool adaptive = true;
  std::string cost_name;
};

// The photometric problem of the pair at --level; the basin runs the host
// solver `regnet register --method conventional` runs, at that level, with
// the basin's iterations, first damping and mode.
void SetUpPhotometric(const ImagePair& pair, const LandscapeCli& c,
                      int num_cells, LandscapeSetup* setup) {
  setup->lambda = c.lambda;
  setup->adaptive = !c.fixed_lambda;
  setup->cost_name = "photometric cost";
  RegistrationOptions ro;
  ro.num_levels = c.num_levels;
  ro.initial_lambda = c.lambda;
  ro.iterations_per_level = c.iterations;
  ro.adaptive_lambda = setup->adaptive;
  ro.num_threads = c.threads;
  if (!c.size.empty()) ParseSize(c.size, &ro.width, &ro.height);
  setup->photometric = std::make_unique<PhotometricProblem>(pair, ro);
  const PhotometricProblem& p = *setup->photometric;
  REGNET_CHECK(c.level >= 0 && c.level < p.NumLevels())
      << "--level " << c.level << " out of range: the pyramid has "
      << p.NumLevels() << " levels";
  setup->problem.jacobians = {PhotometricLandscapeJacobian(&p, c.level)};
  std::printf(
      "%s: photometric cost of level %d of %d (%dx%d), %d cells, "
      "lambda %g (%s)\n",
      pair.name.c_str(), c.level, p.NumLevels(), p.LevelWidth(c.level),
      p.LevelHeight(c.level), num_cells, setup->lambda,
      setup->adaptive ? "adaptive" : "fixed");
}

// One Jacobian kind of the model's feature-metric problem at `level`; the
// basin runs the learned methods' solver (SolveLm) at that level.
LandscapeJacobian ModelLandscapeJacobian(const ModelProblem* mp, int level,
                                         ModelJacobianKind kind,
                                         const RegistrationOptions& solver) {
  LandscapeJacobian j;
  j.name = ModelJacobianKindName(kind);
  j.evaluate = [mp, level, kind](const std::vector<Rigid3d>& poses,
                                 double lambda) {
    return mp->Evaluate(poses, level, lambda, kind);
  };
  j.solve = [mp, level, kind, solver](const std::vector<Rigid3d>& starts) {
    return mp->Solve(starts, level, kind, solver);
  };
  return j;
}

// The model's feature-metric problem at --level, both Jacobian kinds from
// the same features, with the damping the learned methods solve with: the
// model's fixed lambda, fixed at level 0, adaptive at finer levels when the
// model says so.
void SetUpModel(const ImagePair& pair, const LandscapeCli& c,
                const std::vector<std::string>& kinds, int num_cells,
                LandscapeSetup* setup) {
  ModelProblemOptions mo;
  mo.device = c.device;
  mo.num_threads = c.threads;
  mo.batch_size = ModelBatch(c, num_cells);
  setup->model = GetLearnedLibrary().CreateModelProblem(c.model, pair, mo);
  const ModelProblem& mp = *setup->model;
  std::printf("landscape: %s\n", mp.info().Brief().c_str());
  const bool want_learned =
      std::find(kinds.begin(), kinds.end(), "learned") != kinds.end();
  REGNET_CHECK(c.level >= 0 && c.level < mp.NumLevels())
      << "--level " << c.level << " out of range: the model has "
      << mp.NumLevels() << " feature levels (0 = coarsest, the JPN's "
      << "level, to " << mp.NumLevels() - 1 << " = finest)";
  REGNET_CHECK(!want_learned || mp.HasLearnedJacobian())
      << "--jacobian learned: " << mp.info().path
      << " has no Jacobian Prediction Network (jacobian "
      << JacobianModeName(mp.info().config.jacobian_mode)
      << "); use --jacobian numerical";
  REGNET_CHECK(!want_learned || c.level == ModelProblem::kLearnedLevel)
      << "--jacobian learned: the JPN predicts the Jacobian at level "
      << ModelProblem::kLearnedLevel << " only, not at --level " << c.level;
  setup->lambda = c.lambda_given ? c.lambda : mp.FixedLambda();
  setup->adaptive = c.adaptive_lambda ||
                    (!c.fixed_lambda && c.level > 0 && mp.AdaptiveFineLevels());
  setup->cost_name = "feature-metric cost";
  RegistrationOptions solver = mp.SolverOptions();
  solver.iterations_per_level = c.iterations;
  solver.initial_lambda = setup->lambda;
  solver.adaptive_lambda = setup->adaptive;
  for (const std::string& kind : kinds) {
    setup->problem.jacobians.push_back(ModelLandscapeJacobian(
        &mp, c.level,
        kind == "learned" ? ModelJacobianKind::kLearned
                          : ModelJacobianKind::kNumerical,
        solver));
  }
  std::printf(
      "%s: feature-metric cost of model level %d of %d (%dx%d, "
      "%d channels), %d cells, lambda %g (%s)\n",
      pair.name.c_str(), c.level, mp.NumLevels(), mp.LevelWidth(c.level),
      mp.LevelHeight(c.level), mp.info().config.feature_channels[c.level],
      num_cells, setup->lambda, setup->adaptive ? "adaptive" : "fixed");
}

void PrintBasins(const LandscapeResult& result, int iterations) {
  const int cells = result.spec.NumCells();
  for (const LandscapeRun& run : result.runs) {
    int success = 0;
    for (double e : run.basin.final_error_pct)
      success += e < kSuccessReprojectionPercent;
    std::printf(
        "basin %s: %d iterations from %d cells in %.1f ms (%.1f ms with "
        "the reprojection errors); %.1f %% of cells end below %.0f %% "
        "reprojection error\n",
        run.name.c_str(), iterations, cells, run.basin.iterations_ms,
        run.basin.time_ms, 100.0 * success / cells,
        kSuccessReprojectionPercent);
  }
}

// A pose of --method's run, placed on the slice.
struct PoseMarker {
  enum Shape { kNoShape, kDiagonalCross, kSquare };
  // Row name in poses.csv ("initial", a stage's method, "final"), what the
  // pose is, in words, and for drawn markers the figures' short legend.
  std::string name;
  std::string what;
  std::string legend;
  Rigid3d cam1_from_cam0;
  // How the figures draw it (kNoShape: poses.csv only).
  Shape shape = kNoShape;
  // delta = log(T T_gt^-1), the slice's parametrisation (T = exp(delta) T_gt):
  // its values on the sliced axes, and the norms of its translation and
  // rotation (radians) parts off them.
  std::array<double, 2> value = {0.0, 0.0};
  double off_translation = 0.0;
  double off_rotation = 0.0;
  // Whether the sliced values lie inside the slice's ranges (the figures
  // draw it at the edge otherwise).
  bool inside = true;
  // Reprojection error with D0, % of the width.
  double reprojection_pct = 0.0;
};

// The poses of a run of --method from `init`: for A+B the initial pose, A's
// and B's poses and the final one, B's start drawn as a diagonal cross;
// for a single method the initial (its start) and the final pose. The final
// pose is drawn as a square.
std::vector<PoseMarker> MethodMarkers(const std::string& method,
                                      const Rigid3d& init,
                                      const RegistrationResult& result) {
  std::vector<PoseMarker> markers;
  auto add = [&](std::string name, std::string what, const Rigid3d& pose,
                 PoseMarker::Shape shape, std::string legend = "") {
    PoseMarker m;
    m.name = std::move(name);
    m.what = std::move(what);
    m.legend = std::move(legend);
    m.cam1_from_cam0 = pose;
    m.shape = shape;
    markers.push_back(m);
  };
  std::string kept;
  if (result.stages.size() == 2) {
    const StageResult& a = result.stages[0];
    const StageResult& b = result.stages[1];
    const bool b_from_a = b.start != "init";
    add("initial",
        b_from_a ? "the initial pose"
                 : "the initial pose, " + b.method + "'s start (" + a.method +
                       " not trusted)",
        init, b_from_a ? PoseMarker::kNoShape : PoseMarker::kDiagonalCross,
        b.method + "'s start (the initial pose)");
    add(a.method,
        b_from_a ? a.method + "'s pose, " + b.method + "'s start"
                 : a.method + "'s pose",
        a.cam1_from_cam0,
        b_from_a ? PoseMarker::kDiagonalCross : PoseMarker::kNoShape,
        b.method + "'s start (" + a.method + "'s pose)");
    add(b.method, b.method + "'s pose", b.cam1_from_cam0, PoseMarker::kNoShape);
    kept = result.kept_stage < 0
               ? std::string("the initial pose kept")
               : result.stages[result.kept_stage].method + "'s pose kept";
  } else {
    add("initial", "the initial pose, " + method + "'s start", init,
        PoseMarker::kDiagonalCross, "the start");
    kept = TerminationTypeName(result.summary.termination);
  }
  add("final", method + "'s final pose (" + kept + ")", result.cam1_from_cam0,
      PoseMarker::kSquare, "the final pose");
  return markers;
}

// Places `m` on the slice around `gt`.
void PlaceOnSlice(const LandscapeGridSpec& s, const Rigid3d& gt,
                  PoseMarker* m) {
  Vector6d delta = SE3Log(m->cam1_from_cam0 * gt.Inverse());
  m->inside = true;
  for (size_t k = 0; k < s.axes.size(); ++k) {
    m->value[k] = delta[s.axes[k]];
    m->inside = m->inside && std::abs(m->value[k]) <= s.half_ranges[k];
    delta[s.axes[k]] = 0.0;
  }
  m->off_translation = delta.head<3>().norm();
  m->off_rotation = delta.tail<3>().norm();
}

// The marker's centre in the heat maps' cell coordinates (x right, y down;
// the ground truth's cell centre is (grid / 2, grid / 2)), clamped to the
// slice.
std::array<double, 2> MarkerCentre(const LandscapeGridSpec& s,
                                   const PoseMarker& m) {
  std::array<double, 2> c = {s.grid / 2.0, s.grid / 2.0};
  for (size_t k = 0; k < s.axes.size(); ++k) {
    const double r = s.half_ranges[k];
    const double index =
        std::clamp((m.value[k] + r) / (2.0 * r), 0.0, 1.0) * (s.grid - 1);
    c[k] = k == 0 ? index + 0.5 : s.grid - 0.5 - index;
  }
  return c;
}

// The drawn markers over a heat-map panel: a diagonal cross (B's start) or a
// square (the final pose), the size of the ground truth's cross.
void AddPoseMarkers(const LandscapeGridSpec& s,
                    const std::vector<PoseMarker>& markers, ImagePanel* p) {
  const double r = std::max(0.8, s.grid / 40.0);
  for (const PoseMarker& m : markers) {
    const auto [u, v] = MarkerCentre(s, m);
    if (m.shape == PoseMarker::kDiagonalCross) {
      p->overlay.push_back({u - r, v - r, u + r, v + r});
      p->overlay.push_back({u - r, v + r, u + r, v - r});
    } else if (m.shape == PoseMarker::kSquare) {
      p->overlay.push_back({u - r, v - r, u + r, v - r});
      p->overlay.push_back({u + r, v - r, u + r, v + r});
      p->overlay.push_back({u + r, v + r, u - r, v + r});
      p->overlay.push_back({u - r, v + r, u - r, v - r});
    }
  }
}

// What the drawn shapes mean, for the figures' titles ("" without markers).
std::string MarkerLegend(const std::vector<PoseMarker>& markers) {
  std::string legend;
  for (const PoseMarker& m : markers) {
    if (m.shape == PoseMarker::kNoShape) continue;
    legend += std::string(legend.empty() ? "" : ", ") +
              (m.shape == PoseMarker::kSquare ? "square " : "x ") + m.legend;
  }
  return legend.empty() ? legend : legend + ", + ground truth";
}

// poses.csv: one row per marker with its place on the slice (rotations in
// degrees) and its reprojection error.
void WritePosesCsv(const std::string& path, const LandscapeGridSpec& s,
                   const std::vector<PoseMarker>& markers) {
  std::ostringstream csv;
  csv.precision(9);
  csv << "pose";
  for (int axis : s.axes) csv << "," << PoseAxisName(axis);
  csv << ",inside_slice,off_slice_translation,off_slice_rotation_deg,"
         "reprojection_error_pct,marker,description\n";
  for (const PoseMarker& m : markers) {
    csv << m.name;
    for (size_t k = 0; k < s.axes.size(); ++k)
      csv << "," << Shown(s.axes[k], m.value[k]);
    csv << "," << (m.inside ? 1 : 0) << "," << m.off_translation << ","
        << m.off_rotation * 180.0 / M_PI << "," << m.reprojection_pct << ","
        << (m.shape == PoseMarker::kSquare          ? "square"
            : m.shape == PoseMarker::kDiagonalCross ? "cross"
                                                    : "")
        << ",\"" << m.what << "\"\n";
  }
  WriteFileAtomic(path, csv.str());
}

void PrintMarkers(const LandscapeGridSpec& s,
                  const std::vector<PoseMarker>& markers) {
  for (const PoseMarker& m : markers) {
    std::printf("%s:", m.what.c_str());
    for (size_t k = 0; k < s.axes.size(); ++k) {
      std::printf(" %s = %.4g", PoseAxisName(s.axes[k]),
                  Shown(s.axes[k], m.value[k]));
    }
    std::printf(
        "%s; off the slice %.4g (translation), %.3g deg (rotation); "
        "reprojection error %.3g %%\n",
        m.inside ? "" : " (outside the slice)", m.off_translation,
        m.off_rotation * 180.0 / M_PI, m.reprojection_pct);
  }
}

// Heat map of the cost with one step-field panel per Jacobian kind, the 3-D
// surface and the basin panels.
void WriteTwoAxisFigures(const LandscapeResult& result,
                         const std::string& where,
                         const std::string& heat_title,
                         const std::string& cost_name, double cmin, double cmax,
                         const std::string& basin_title, double basin_max,
                         const std::vector<PoseMarker>& markers,
                         const FigureOutputOptions& output,
                         const fs::path& out) {
  const LandscapeGridSpec& spec = result.spec;
  const LandscapeSlice& cost = result.cost();
  Figure heat;
  heat.title = heat_title;
  ImagePanel cp =
      ImagePanel::Scalar(cost_name, GridImage(spec, cost.cost),
                         ColorMap::kViridis, cmin, cmax, CostUnit(cost_name));
  SetAxes(spec, &cp);
  AddGroundTruthMarker(spec, &cp);
  AddPoseMarkers(spec, markers, &cp);
  heat.panels.push_back(cp);
  for (const LandscapeRun& r : result.runs) {
    ImagePanel sp = cp;
    sp.title = "LM step, " + r.name + " Jacobian";
    sp.overlay.clear();
    AddStepArrows(r.slice, &sp);
    AddGroundTruthMarker(spec, &sp);
    AddPoseMarkers(spec, markers, &sp);
    heat.panels.push_back(sp);
  }
  FigureOptions fo;
  fo.columns = static_cast<int>(heat.panels.size());
  fo.panel_width = 360;
  WriteFigure(heat, fo, output, (out / "cost_heatmap.png").string());

  SurfaceSpec surface;
  surface.nx = surface.ny = spec.grid;
  surface.values = cost.cost;
  surface.x_min = Shown(spec.axes[0], -spec.half_ranges[0]);
  surface.x_max = Shown(spec.axes[0], spec.half_ranges[0]);
  surface.y_min = Shown(spec.axes[1], -spec.half_ranges[1]);
  surface.y_max = Shown(spec.axes[1], spec.half_ranges[1]);
  surface.x_label = AxisLabel(spec.axes[0]);
  surface.y_label = AxisLabel(spec.axes[1]);
  surface.value_label = CostLabel(cost_name);
  surface.title = where;
  WriteSurface(surface, output, (out / "cost_surface.png").string());

  if (!result.has_basin) return;
  Figure bf;
  bf.title = basin_title;
  for (const LandscapeRun& r : result.runs) {
    ImagePanel bp = ImagePanel::Scalar(
        r.name + " Jacobian" +
            (markers.empty() ? "" : "; x start, square final pose"),
        GridImage(spec, r.basin.final_error_pct), ColorMap::kCividis, 0.0,
        basin_max, "% of width");
    SetAxes(spec, &bp);
    AddGroundTruthMarker(spec, &bp);
    AddPoseMarkers(spec, markers, &bp);
    bf.panels.push_back(bp);
  }
  FigureOptions fo2;
  fo2.columns = static_cast<int>(bf.panels.size());
  fo2.panel_width = 360;
  WriteFigure(bf, fo2, output, (out / "basin.png").string());
}

// A line of the valid (finite) values of `y` over the axis values `xs`.
LineSeries ValidSeries(const std::string& name, const std::vector<double>& xs,
                       const std::vector<double>& y) {
  LineSeries s;
  s.name = name;
  for (size_t i = 0; i < xs.size(); ++i) {
    if (std::isfinite(y[i])) {
      s.x.push_back(xs[i]);
      s.y.push_back(y[i]);
    }
  }
  return s;
}

// The drawn markers as dashed vertical lines over the range of `values`.
void AddMarkerLines(int axis, const std::vector<double>& values,
                    const std::vector<PoseMarker>& markers,
                    LineChartSpec* chart) {
  double lo = INFINITY, hi = -INFINITY;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (!(hi >= lo)) return;
  for (const PoseMarker& m : markers) {
    if (m.shape == PoseMarker::kNoShape || !m.inside) continue;
    LineSeries line;
    line.name = m.legend;
    line.x = {Shown(axis, m.value[0]), Shown(axis, m.value[0])};
    line.y = {lo, hi};
    line.dashed = true;
    chart->series.push_back(line);
  }
}

// 1-D slices as line charts: the cost, the step of each Jacobian kind and the
// basin.
void WriteOneAxisCharts(const LandscapeResult& result, const std::string& where,
                        const std::string& cost_name,
                        const std::string& pair_name, int iterations,
                        const std::vector<PoseMarker>& markers,
                        const FigureOutputOptions& output,
                        const fs::path& out) {
  const LandscapeGridSpec& spec = result.spec;
  const int axis = spec.axes[0];
  std::vector<double> xs(spec.grid);
  for (int i = 0; i < spec.grid; ++i) xs[i] = Shown(axis, spec.Value(0, i));
  LineChartSpec cc;
  cc.title = where;
  cc.x_label = AxisLabel(axis);
  cc.y_label = CostLabel(cost_name);
  cc.series.push_back(ValidSeries(cost_name, xs, result.cost().cost));
  AddMarkerLines(axis, result.cost().cost, markers, &cc);
  WriteLineChart(cc, output, (out / "cost.png").string());
  LineChartSpec sc;
  sc.title = pair_name + ": LM step along " + PoseAxisName(axis);
  sc.x_label = AxisLabel(axis);
  sc.y_label = "step " + AxisLabel(axis);
  for (const LandscapeRun& r : result.runs) {
    std::vector<double> y(spec.grid);
    for (int i = 0; i < spec.grid; ++i) {
      y[i] = std::isnan(r.slice.cost[i]) ? NAN
                                         : Shown(axis, r.slice.step[i][axis]);
    }
    sc.series.push_back(ValidSeries(r.name, xs, y));
  }
  WriteLineChart(sc, output, (out / "step.png").string());
  if (!result.has_basin) return;
  LineChartSpec bc;
  bc.title = pair_name + ": reprojection error after " +
             std::to_string(iterations) + " LM iterations";
  bc.x_label = "initial offset, " + AxisLabel(axis);
  bc.y_label = "reprojection error (% of width)";
  LineSeries init =
      ValidSeries("initial", xs, result.runs.front().basin.initial_error_pct);
  init.dashed = true;
  bc.series.push_back(init);
  for (const LandscapeRun& r : result.runs)
    bc.series.push_back(ValidSeries(r.name, xs, r.basin.final_error_pct));
  WriteLineChart(bc, output, (out / "basin.png").string());
}

// landscape.csv and the figures of a 2-D or 1-D slice.
void WriteLandscapeOutputs(const LandscapeResult& result,
                           const LandscapeSetup& setup, const LandscapeCli& c,
                           const std::string& pair_name,
                           const std::vector<PoseMarker>& markers) {
  const fs::path out(c.out);
  fs::create_directories(out);
  const bool with_model = setup.model != nullptr;
  WriteLandscapeCsv((out / "landscape.csv").string(), result,
                    with_model ? "feature_metric_cost" : "photometric_cost");
  if (!markers.empty())
    WritePosesCsv((out / "poses.csv").string(), result.spec, markers);
  REGNET_CHECK(result.cost().MinCostCell() >= 0)
      << "pair '" << pair_name
      << "': no cell of the slice has enough valid pixels";
  const std::string where =
      pair_name + ", " + setup.cost_name + ", level " +
      std::to_string(c.level) + (with_model ? " of the model" : "") +
      (c.method.empty() ? "" : " (" + RefiningMethod(c.method) + "'s problem)");
  if (result.spec.axes.size() == 1) {
    WriteOneAxisCharts(result, where, setup.cost_name, pair_name, c.iterations,
                       markers, c.output, out);
    return;
  }
  double cmin = INFINITY, cmax = -INFINITY;
  for (double v : result.cost().cost) {
    if (std::isnan(v)) continue;
    cmin = std::min(cmin, v);
    cmax = std::max(cmax, v);
  }
  if (!(cmax > cmin)) cmax = cmin + 1e-12;
  const std::string basin_title =
      pair_name + ", " + setup.cost_name + ": final reprojection error after " +
      std::to_string(c.iterations) + " LM iterations (% of width)";
  // With --method the heat map's title says what its markers are (the level
  // is in the surface's title).
  const std::string heat_title =
      markers.empty()
          ? where
          : pair_name + ", " + c.method + ": " + MarkerLegend(markers);
  WriteTwoAxisFigures(result, where, heat_title, setup.cost_name, cmin, cmax,
                      basin_title, c.basin_max, markers, c.output, out);
}

// Runs --method once on the pair from --init (RGB-D mode) and places its
// poses on the slice.
std::vector<PoseMarker> RunMethodOnPair(
    const LandscapeCli& c, const ImagePair& pair, const LandscapeGridSpec& spec,
    const ReprojectionErrorEvaluator& reprojection) {
  MethodOptions mo;
  mo.mode = DepthMode::kRgbd;
  mo.iterations_per_level = c.method_iters;
  mo.model_path = c.model;
  mo.num_threads = c.threads;
  if (!c.size.empty()) ParseSize(c.size, &mo.width, &mo.height);
  const auto method = CreateRegistrationMethod(c.method, mo);
  const Rigid3d init = InitialPose(pair, ParseInit(c.init));
  const RegistrationResult result = method->Register(pair, init);
  std::string outcome = TerminationTypeName(result.summary.termination);
  if (!result.summary.message.empty())
    outcome += " (" + result.summary.message + ")";
  std::printf("%s from %s: %s\n", c.method.c_str(), c.init.c_str(),
              outcome.c_str());
  std::vector<PoseMarker> markers = MethodMarkers(c.method, init, result);
  std::vector<Rigid3d> poses;
  for (PoseMarker& m : markers) {
    PlaceOnSlice(spec, pair.cam1_from_cam0(), &m);
    poses.push_back(m.cam1_from_cam0);
  }
  const std::vector<double> pct = reprojection.Percent(poses, 1);
  for (size_t i = 0; i < markers.size(); ++i)
    markers[i].reprojection_pct = pct[i];
  PrintMarkers(spec, markers);
  return markers;
}

}  // namespace

int RunLandscape(int argc, char** argv) {
  CLI::App app{
      "Slice the registration energy around the ground-truth pose of one pair "
      "over one or two of the six pose axes (tx ty tz rx ry rz of the left "
      "perturbation exp(delta) * T_gt): the cost (photometric, or with --model "
      "the model's feature-metric cost at one of its levels) as a heat map and "
      "a 3-D surface, the LM step field of each Jacobian kind (numerical; "
      "learned = the model's JPN at level 0) as arrows over the cost, and the "
      "convergence basin (the registration's own LM solver, K iterations at "
      "the sliced level from every cell, coloured by the final reprojection "
      "error, all kinds on one colour scale). With --method A+B the slice is "
      "the refining stage B's problem and the figures mark where B started "
      "(A's pose) and the composed method's final pose (also in poses.csv). "
      "Writes the figures (PNG, PDF or SVG: --format) and landscape.csv to "
      "DIR; without DISPLAY it renders on a private Xvfb.",
      "regnet landscape"};
  LandscapeCli c;
  AddLandscapeOptions(&app, &c);
  AddDatasetOptions(app, &c.dataset);
  AddForceOption(app, &c.force);
  AddFigureOutputOptions(app, &c.figure_flags);
  return RunCommand(app, argc, argv, [&]() {
    CheckDatasetOptions(c.dataset);
    CheckInputFile(c.model, "--model");
    CheckOutputPath(c.out, "--out", c.force);
    c.output = c.figure_flags.Parse();
    int width = 0, height = 0;
    if (!c.size.empty()) ParseSize(c.size, &width, &height);
    c.lambda_given = app.count("--lambda") > 0;
    c.levels_given = app.count("--levels") > 0;
    c.batch_given = app.count("--batch") > 0;
    c.jacobian_given = app.count("--jacobian") > 0;
    c.init_given = app.count("--init") > 0;
    c.iters_given = app.count("--iters") > 0;
    CheckMethodOptions(&c);
    RequireDisplay("regnet landscape");
    LandscapeOptions options;
    options.spec = ParseGridSpec(c);
    options.basin = !c.no_basin;
    options.batch_size =
        SlicesModelCost(c) ? ModelBatch(c, options.spec.NumCells()) : c.batch;
    const std::vector<std::string> kinds = ParseJacobianKinds(c);

    auto dataset = OpenDataset(c.data, c.dataset);
    const ImagePair pair = dataset->ReadPair(dataset->IndexOf(c.pair_name));
    REGNET_CHECK(!pair.v0.depth.empty())
        << "pair '" << pair.name << "': the landscape needs v0's depth";
    LandscapeSetup setup;
    if (SlicesModelCost(c)) {
      SetUpModel(pair, c, kinds, options.spec.NumCells(), &setup);
    } else {
      SetUpPhotometric(pair, c, options.spec.NumCells(), &setup);
    }
    std::fflush(stdout);
    setup.problem.cam1_from_cam0_gt = pair.cam1_from_cam0();
    const ReprojectionErrorEvaluator reprojection(pair);
    setup.problem.reprojection_pct = [&](const std::vector<Rigid3d>& poses) {
      return reprojection.Percent(poses, c.threads);
    };
    const std::vector<PoseMarker> markers =
        c.method.empty() ? std::vector<PoseMarker>()
                         : RunMethodOnPair(c, pair, options.spec, reprojection);
    options.lambda = setup.lambda;
    options.show_progress = !c.quiet && isatty(fileno(stderr)) != 0;

    const LandscapeResult result = ComputeLandscape(setup.problem, options);
    if (result.has_basin) PrintBasins(result, c.iterations);
    const int min_cell = result.cost().MinCostCell();
    std::printf("%s minimum at cell %d (ground truth cell %d)\n",
                setup.cost_name.c_str(), min_cell,
                options.spec.GroundTruthCell());
    WriteLandscapeOutputs(result, setup, c, pair.name, markers);
    std::printf("wrote %s\n", c.out.c_str());
    return 0;
  });
}

}  // namespace regnet
