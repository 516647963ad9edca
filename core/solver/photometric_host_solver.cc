#include "core/solver/photometric_host_solver.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include "core/solver/lm_strategy.h"
#include "core/util/check.h"
#include "core/util/parallel.h"

namespace regnet {

namespace {

// Points are processed in chunks: branch-free loops over a chunk compute the
// terms (zero where not valid) as structure-of-arrays rows, then the normal
// equations are summed with lane-parallel float dot products (vectorised
// without reassociation) and added to double totals once per block.
constexpr int kChunk = 64;
constexpr int kLanes = 8;
// Points per block of the reduction: blocks are summed in a fixed order, so
// the result does not depend on the number of threads.
constexpr int kBlock = 16 * kChunk;
// Rows of the accumulated system: J (6 columns) and r.
constexpr int kRows = 7;
constexpr int kPairs = kRows * (kRows + 1) / 2;

constexpr int PairIndex(int a, int b) {
  // Upper triangle (a <= b) of the 7 x 7 outer product, row-major.
  return a * kRows - a * (a - 1) / 2 + (b - a);
}

struct PoseF {
  float r[9];
  float t[3];
};

PoseF ToPoseF(const Rigid3d& pose) {
  PoseF p;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) p.r[3 * i + j] = pose.rotation(i, j);
    p.t[i] = pose.translation(i);
  }
  return p;
}

// Double sums over valid terms: the upper triangle of [J r]^T [J r] (J^T J,
// J^T r and r^T r) and the count.
struct Sums {
  double v[kPairs] = {};
  long n = 0;

  void Add(const Sums& o) {
    for (int i = 0; i < kPairs; ++i) v[i] += o.v[i];
    n += o.n;
  }
};

}  // namespace

namespace internal {

struct PhotometricHostLevel {
  int width1 = 0;
  int height1 = 0;
  // (I2, dI2/du, dI2/dv, 0) per pixel of v1, rows of width1 + 1 pixels and
  // height1 + 1 rows: the extra column / row repeats the border so that the
  // far bilinear tap at the last pixel centre (weight 0) needs no clamp.
  std::unique_ptr<float[]> f2;  // uninitialised until PrepareLevel fills it
  int stride = 0;               // floats per row of f2
  // v1's intrinsics.
  float fx = 1, fy = 1, skew = 0, cx = 0, cy = 0;
  // Bilinear taps inside (core/warp.h BilinearInside): u in [0.5, umax].
  float umax = 0, vmax = 0;
  float min_z = 1e-6f;
  // Selected v0 pixels, structure of arrays: X = D K0^-1 (x + 0.5, y + 0.5, 1),
  // f1 and the pixel index (row-major). num_points are real; the arrays are
  // zero-padded to whole chunks.
  int num_points = 0;
  std::vector<float> px, py, pz, f1;
  std::vector<int> pixel;
  int width0 = 0;
};

}  // namespace internal

namespace {

using HostLevel = internal::PhotometricHostLevel;

// The terms of one chunk of points [c0, c0 + kChunk): rows 0..5 = J (when
// asked for), row 6 = r, zero where not valid; valid = 1 or 0.
struct ChunkTerms {
  alignas(16) float rows[kRows][kChunk];
  alignas(16) float valid[kChunk];
  int num_valid = 0;
};

// Warp, bilinear sample of (I2, dI2/du, dI2/dv) and J rows of one chunk.
// Written as separate branch-free loops over the chunk so that the compiler
// vectorises the arithmetic; only the image taps are gathered one by one.
void ComputeChunk(const HostLevel& l, const PoseF& t, int c0, bool jacobian,
                  ChunkTerms* out) {
  const float r0 = t.r[0], r1 = t.r[1], r2 = t.r[2], r3 = t.r[3], r4 = t.r[4],
              r5 = t.r[5], r6 = t.r[6], r7 = t.r[7], r8 = t.r[8], t0 = t.t[0],
              t1 = t.t[1], t2 = t.t[2];
  const float fx = l.fx, fy = l.fy, skew = l.skew, cx = l.cx, cy = l.cy;
  const float umax = l.umax, vmax = l.vmax, min_z = l.min_z;
  const int stride = l.stride;
  const int count = std::min(kChunk, l.num_points - c0);
  const float* __restrict px = l.px.data() + c0;
  const float* __restrict py = l.py.data() + c0;
  const float* __restrict pz = l.pz.data() + c0;
  const float* __restrict f1 = l.f1.data() + c0;
  alignas(16) float qx[kChunk], qy[kChunk], qz[kChunk], iz[kChunk];
  alignas(16) float ax[kChunk], ay[kChunk];
  alignas(16) int col[kChunk], row[kChunk];
  alignas(16) float s0[kChunk], su[kChunk], sv[kChunk];
  float* __restrict valid = out->valid;

  // q = T X, projection, validity (in front: z > min_z; inside: every
  // bilinear tap of non-zero weight in v1, core/warp.h BilinearInside).
  for (int i = 0; i < kChunk; ++i) {
    const float x = px[i], y = py[i], z = pz[i];
    const float a = r0 * x + r1 * y + r2 * z + t0;
    const float b = r3 * x + r4 * y + r5 * z + t1;
    const float c = r6 * x + r7 * y + r8 * z + t2;
    const bool front = c > min_z;
    const float inv = 1.0f / (front ? c : 1.0f);
    const float xn = a * inv, yn = b * inv;
    const float u = fx * xn + skew * yn + cx;
    const float v = fy * yn + cy;
    const bool ok = front & (i < count) & (u >= 0.5f) & (u <= umax) &
                    (v >= 0.5f) & (v <= vmax);
    // Continuous (u, v) reads pixel position (u - 0.5, v - 0.5); invalid
    // points read pixel 0 (finite, discarded).
    const float sx = ok ? u - 0.5f : 0.0f, sy = ok ? v - 0.5f : 0.0f;
    const int xi = static_cast<int>(sx), yi = static_cast<int>(sy);
    ax[i] = sx - static_cast<float>(xi);
    ay[i] = sy - static_cast<float>(yi);
    col[i] = 4 * xi;
    row[i] = yi;
    valid[i] = ok ? 1.0f : 0.0f;
    qx[i] = a;
    qy[i] = b;
    qz[i] = c;
    iz[i] = inv;
  }
  float m = 0.0f;
  for (int i = 0; i < kChunk; ++i) m += valid[i];
  out->num_valid = static_cast<int>(m);
  if (out->num_valid == 0) {
    // Whole chunks outside v1 are common (rows of v0 that leave the image):
    // skip the taps and J.
    std::fill_n(&out->rows[0][0], kRows * kChunk, 0.0f);
    return;
  }
  // Bilinear taps (the gather).
  const float* __restrict f2 = l.f2.get();
  alignas(16) float sample[kChunk][4];
  if (jacobian) {
    for (int i = 0; i < kChunk; ++i) {
      using A4 = Eigen::Map<const Eigen::Array4f, Eigen::Aligned16>;
      const float* p0 = f2 + static_cast<size_t>(row[i]) * stride + col[i];
      const float* p1 = p0 + stride;
      const float bx = ax[i], by = ay[i];
      const Eigen::Array4f top = (1.0f - bx) * A4(p0) + bx * A4(p0 + 4);
      const Eigen::Array4f bottom = (1.0f - bx) * A4(p1) + bx * A4(p1 + 4);
      Eigen::Map<Eigen::Array4f, Eigen::Aligned16> out4(sample[i]);
      out4 = (1.0f - by) * top + by * bottom;
    }
    for (int i = 0; i < kChunk; ++i) {
      s0[i] = sample[i][0];
      su[i] = sample[i][1];
      sv[i] = sample[i][2];
    }
  } else {
    for (int i = 0; i < kChunk; ++i) {
      const float* p0 = f2 + static_cast<size_t>(row[i]) * stride + col[i];
      const float* p1 = p0 + stride;
      const float bx = ax[i], by = ay[i];
      // The same expression as channel 0 above (same rounding), so a cost
      // does not depend on whether J was computed with it.
      s0[i] = (1.0f - by) * ((1.0f - bx) * p0[0] + bx * p0[4]) +
              by * ((1.0f - bx) * p1[0] + bx * p1[4]);
    }
  }
  float* __restrict r = out->rows[6];
  for (int i = 0; i < kChunk; ++i) {
    const float d = f1[i] - s0[i];
    r[i] = valid[i] != 0.0f ? d : 0.0f;
  }
  if (!jacobian) return;
  // dr/d delta = -(dI2/du du/d delta + dI2/dv dv/d delta) (Eq. 5). With
  // g = dI2/du du/dq + dI2/dv dv/dq (the image gradient pulled back to the
  // point q = T X in cam1) and dq/d delta = [I | -[q]x] (core/se3.h), the row
  // is -[g, q x g].
  float* __restrict j0 = out->rows[0];
  float* __restrict j1 = out->rows[1];
  float* __restrict j2 = out->rows[2];
  float* __restrict j3 = out->rows[3];
  float* __restrict j4 = out->rows[4];
  float* __restrict j5 = out->rows[5];
  for (int i = 0; i < kChunk; ++i) {
    const bool ok = valid[i] != 0.0f;
    const float gu = su[i], gv = sv[i];
    const float a = qx[i], b = qy[i], c = qz[i], inv = iz[i];
    const float gx = gu * fx * inv;
    const float gy = (gu * skew + gv * fy) * inv;
    const float gz = -(gu * (fx * a + skew * b) + gv * fy * b) * inv * inv;
    j0[i] = ok ? -gx : 0.0f;
    j1[i] = ok ? -gy : 0.0f;
    j2[i] = ok ? -gz : 0.0f;
    j3[i] = ok ? -(b * gz - c * gy) : 0.0f;
    j4[i] = ok ? -(c * gx - a * gz) : 0.0f;
    j5[i] = ok ? -(a * gy - b * gx) : 0.0f;
  }
}

// Sums over the chunks [begin, end) (multiples of kChunk) of level l at pose
// t; J rows only when `jacobian` (else only r^T r and the count).
void Accumulate(const HostLevel& l, const PoseF& t, int begin, int end,
                bool jacobian, Sums* sums) {
  ChunkTerms terms;
  const int first = jacobian ? 0 : 6;
  // Lane-parallel float sums over the block (vectorised without
  // reassociation), added to the double totals once per block.
  alignas(16) float lanes[kPairs][kLanes] = {};
  long n = 0;
  for (int c0 = begin; c0 < end; c0 += kChunk) {
    ComputeChunk(l, t, c0, jacobian, &terms);
    if (terms.num_valid == 0) continue;
    n += terms.num_valid;
    for (int a = first; a < kRows; ++a) {
      for (int b = a; b < kRows; ++b) {
        float* lane = lanes[PairIndex(a, b)];
        const float* ra = terms.rows[a];
        const float* rb = terms.rows[b];
        for (int i = 0; i < kChunk; i += kLanes)
          for (int e = 0; e < kLanes; ++e) lane[e] += ra[i + e] * rb[i + e];
      }
    }
  }
  sums->n += n;
  for (int p = 0; p < kPairs; ++p) {
    double s = 0.0;
    for (int e = 0; e < kLanes; ++e) s += lanes[p][e];
    sums->v[p] += s;
  }
}

// Sums over all selected points of a level, blockwise (fixed order whatever
// the thread count).
Sums AccumulateLevel(const HostLevel& l, const Rigid3d& pose, bool jacobian,
                     int num_threads) {
  const PoseF t = ToPoseF(pose);
  const int n = static_cast<int>(l.px.size());  // whole chunks
  const int blocks = (n + kBlock - 1) / kBlock;
  Sums total;
  if (num_threads <= 1 || blocks <= 1) {
    for (int b = 0; b < blocks; ++b) {
      Sums s;
      Accumulate(l, t, b * kBlock, std::min(n, (b + 1) * kBlock), jacobian, &s);
      total.Add(s);
    }
    return total;
  }
  std::vector<Sums> partial(blocks);
  ParallelFor(blocks, num_threads, [&](int b) {
    Accumulate(l, t, b * kBlock, std::min(n, (b + 1) * kBlock), jacobian,
               &partial[b]);
  });
  for (const Sums& s : partial) total.Add(s);
  return total;
}

// What one evaluation of a level gives the LM.
struct LevelEval {
  double cost = 0.0;
  int num_valid = 0;
  Matrix6d hessian = Matrix6d::Zero();   // J^T J / n
  Vector6d gradient = Vector6d::Zero();  // J^T r / n
};

LevelEval FromSums(const Sums& s, bool jacobian) {
  LevelEval e;
  e.num_valid = static_cast<int>(s.n);
  const double n = static_cast<double>(std::max<long>(s.n, 1));
  e.cost = s.v[PairIndex(6, 6)] / n;
  if (jacobian) {
    for (int a = 0; a < 6; ++a) {
      for (int b = a; b < 6; ++b) {
        e.hessian(a, b) = e.hessian(b, a) = s.v[PairIndex(a, b)] / n;
      }
      e.gradient(a) = s.v[PairIndex(a, 6)] / n;
    }
  }
  return e;
}

// Central differences with replicated borders (FeaturesWithCentralDifferences,
// Eq. 7) of row y of a one-channel image: du[x], dv[x].
void CentralDifferencesRow(const ImageF& im, int y, float* du, float* dv) {
  const int w = im.width(), h = im.height();
  const float* row = im.data() + static_cast<size_t>(y) * w;
  const float* up = im.data() + static_cast<size_t>(std::max(y - 1, 0)) * w;
  const float* down =
      im.data() + static_cast<size_t>(std::min(y + 1, h - 1)) * w;
  // Interior columns without clamping (vectorised), then the two borders.
  for (int x = 1; x + 1 < w; ++x) du[x] = 0.5f * (row[x + 1] - row[x - 1]);
  du[0] = 0.5f * (row[std::min(1, w - 1)] - row[0]);
  if (w > 1) du[w - 1] = 0.5f * (row[w - 1] - row[w - 2]);
  for (int x = 0; x < w; ++x) dv[x] = 0.5f * (down[x] - up[x]);
}

// Keeps (keep[i] = 1) the pixel of largest score in each b x b block that
// has a candidate (score >= 0; the first in row-major order on ties) and
// returns how many it kept. `keep` must be all 0.
int KeepBestOfBlocks(const std::vector<float>& score, int w, int h, int block,
                     std::vector<uint8_t>* keep) {
  int count = 0;
  for (int by = 0; by < h; by += block) {
    const int y_end = std::min(h, by + block);
    for (int bx = 0; bx < w; bx += block) {
      const int x_end = std::min(w, bx + block);
      float best = -1.0f;
      int best_pixel = -1;
      for (int y = by; y < y_end; ++y) {
        const float* srow = score.data() + static_cast<size_t>(y) * w;
        for (int x = bx; x < x_end; ++x) {
          const bool better = srow[x] > best;  // branch-free running maximum
          best = better ? srow[x] : best;
          best_pixel = better ? y * w + x : best_pixel;
        }
      }
      if (best_pixel < 0) continue;
      (*keep)[best_pixel] = 1;
      ++count;
    }
  }
  return count;
}

// The v0 pixels of a level that enter the cost (keep[i] = 1, row-major) and
// their count: depth > 0 and a squared central-difference gradient of at
// least min_gradient^2 make a candidate; with a point budget smaller than the
// number of candidates, only the candidate of largest gradient in each b x b
// block stays, with the smallest b that keeps at most the budget.
int SelectPixels(const ImageF& f1, const ImageF& d0,
                 const RegistrationOptions& options,
                 std::vector<uint8_t>* keep) {
  const int w = f1.width(), h = f1.height();
  const float min_gradient2 =
      static_cast<float>(options.min_gradient * options.min_gradient);
  const int budget = options.max_points_per_level;
  const bool need_gradient = min_gradient2 > 0.0f || budget > 0;
  // Per pixel: the squared gradient of a candidate, -1 otherwise.
  std::vector<float> score(static_cast<size_t>(w) * h);
  std::vector<float> du(w), dv(w);
  int candidates = 0;
  for (int y = 0; y < h; ++y) {
    if (need_gradient) CentralDifferencesRow(f1, y, du.data(), dv.data());
    const float* drow = d0.data() + static_cast<size_t>(y) * w;
    float* srow = score.data() + static_cast<size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      float g2 = need_gradient ? du[x] * du[x] + dv[x] * dv[x] : 0.0f;
      // Without a threshold a NaN gradient neither excludes nor wins (the
      // same pixels enter with or without a budget).
      if (min_gradient2 == 0.0f && std::isnan(g2)) g2 = 0.0f;
      const bool ok = drow[x] > 0.0f && g2 >= min_gradient2;
      srow[x] = ok ? g2 : -1.0f;
      candidates += ok;
    }
  }
  keep->assign(score.size(), 0);
  if (budget == 0 || candidates <= budget) {
    for (size_t i = 0; i < score.size(); ++i) (*keep)[i] = score[i] >= 0.0f;
    return candidates;
  }
  // candidates / b^2 <= budget is necessary; with scattered candidates more
  // blocks are non-empty than that, so b grows until the count fits.
  int block = 2;
  while (static_cast<int64_t>(candidates) >
         static_cast<int64_t>(budget) * block * block)
    ++block;
  for (;; ++block) {
    const int count = KeepBestOfBlocks(score, w, h, block, keep);
    if (count <= budget) return count;
    std::fill(keep->begin(), keep->end(), 0);
  }
}

std::unique_ptr<HostLevel> PrepareLevel(const PhotometricLevel& level,
                                        const RegistrationOptions& options) {
  const ImageF& f1 = level.image0;
  const ImageF& f2 = level.image1;
  const ImageF& d0 = level.depth0;
  REGNET_CHECK(f1.channels() == 1 && f2.channels() == 1 && d0.channels() == 1)
      << "the host photometric solver needs one-channel images and depth";
  REGNET_CHECK(!f1.empty() && !f2.empty() && d0.width() == f1.width() &&
               d0.height() == f1.height())
      << "photometric level: image0 " << f1.width() << "x" << f1.height()
      << ", depth0 " << d0.width() << "x" << d0.height() << ", image1 "
      << f2.width() << "x" << f2.height();
  auto l = std::make_unique<HostLevel>();
  const int w1 = f2.width(), h1 = f2.height();
  l->width1 = w1;
  l->height1 = h1;
  l->stride = 4 * (w1 + 1);
  l->f2.reset(new float[static_cast<size_t>(l->stride) * (h1 + 1)]);
  // The gather reads each pixel's 4 floats as one aligned packet.
  REGNET_CHECK(reinterpret_cast<uintptr_t>(l->f2.get()) % 16 == 0)
      << "the interleaved f2 buffer is not 16-byte aligned";
  std::vector<float> du(w1), dv(w1);
  for (int y = 0; y < h1; ++y) {
    CentralDifferencesRow(f2, y, du.data(), dv.data());
    const float* src = f2.data() + static_cast<size_t>(y) * w1;
    float* p = l->f2.get() + static_cast<size_t>(y) * l->stride;
    for (int x = 0; x < w1; ++x) {
      p[4 * x] = src[x];
      p[4 * x + 1] = du[x];
      p[4 * x + 2] = dv[x];
      p[4 * x + 3] = 0.0f;
    }
    for (int c = 0; c < 4; ++c) p[4 * w1 + c] = p[4 * (w1 - 1) + c];
  }
  std::copy_n(l->f2.get() + static_cast<size_t>(h1 - 1) * l->stride, l->stride,
              l->f2.get() + static_cast<size_t>(h1) * l->stride);
  const PinholeCamera& c1 = level.camera1;
  l->fx = static_cast<float>(c1.fx);
  l->fy = static_cast<float>(c1.fy);
  l->skew = static_cast<float>(c1.skew);
  l->cx = static_cast<float>(c1.cx);
  l->cy = static_cast<float>(c1.cy);
  l->umax = static_cast<float>(w1) - 0.5f;
  l->vmax = static_cast<float>(h1) - 0.5f;
  l->min_z = static_cast<float>(options.min_z);

  // Back-projection: the ray K0^-1 (x + 0.5, y + 0.5, 1) is affine in x along
  // a row.
  const Eigen::Matrix3d k0_inv = level.camera0.KInverse();
  const int w0 = f1.width(), h0 = f1.height();
  l->width0 = w0;
  std::vector<uint8_t> keep;
  const int count = SelectPixels(f1, d0, options, &keep);
  l->num_points = count;
  const size_t padded =
      (static_cast<size_t>(count) + kChunk - 1) / kChunk * kChunk;
  for (std::vector<float>* v : {&l->px, &l->py, &l->pz, &l->f1})
    v->assign(padded, 0.0f);
  l->pixel.resize(count);
  const Eigen::Vector3d step = k0_inv.col(0);
  int k = 0;
  for (int y = 0; y < h0; ++y) {
    const Eigen::Vector3d base = k0_inv * Eigen::Vector3d(0.5, y + 0.5, 1.0);
    const float* drow = d0.data() + static_cast<size_t>(y) * w0;
    const float* frow = f1.data() + static_cast<size_t>(y) * w0;
    const uint8_t* krow = keep.data() + static_cast<size_t>(y) * w0;
    for (int x = 0; x < w0; ++x) {
      if (!krow[x]) continue;
      const double d = drow[x];
      l->px[k] = static_cast<float>(d * (base.x() + x * step.x()));
      l->py[k] = static_cast<float>(d * (base.y() + x * step.y()));
      l->pz[k] = static_cast<float>(d * (base.z() + x * step.z()));
      l->f1[k] = frow[x];
      l->pixel[k] = y * w0 + x;
      ++k;
    }
  }
  return l;
}

}  // namespace

PhotometricHostSolver::PhotometricHostSolver(
    std::vector<PhotometricLevel> levels, const RegistrationOptions& options)
    : options_(options), levels_(std::move(levels)) {
  options_.Check();
  REGNET_CHECK(!levels_.empty()) << "the host solver needs at least one level";
  for (const PhotometricLevel& level : levels_)
    host_levels_.push_back(PrepareLevel(level, options_));
}

PhotometricHostSolver::~PhotometricHostSolver() = default;

int PhotometricHostSolver::NumLevels() const {
  return static_cast<int>(levels_.size());
}

const PhotometricLevel& PhotometricHostSolver::Level(int level) const {
  REGNET_CHECK(level >= 0 && level < NumLevels()) << "no level " << level;
  return levels_[level];
}

int PhotometricHostSolver::NumSelectedPixels(int level) const {
  REGNET_CHECK(level >= 0 && level < NumLevels()) << "no level " << level;
  return host_levels_[level]->num_points;
}

CostAndStep PhotometricHostSolver::Evaluate(const Rigid3d& pose, int level,
                                            double lambda) const {
  return EvaluateOne(pose, level, lambda, options_.num_threads);
}

int PhotometricHostSolver::ThreadsPerPose(size_t num_poses) const {
  return num_poses <= 1 ? options_.num_threads : 1;
}

std::vector<CostAndStep> PhotometricHostSolver::Evaluate(
    const std::vector<Rigid3d>& poses, int level, double lambda) const {
  REGNET_CHECK(level >= 0 && level < NumLevels())
      << "no level " << level << " (the problem has " << NumLevels() << ")";
  std::vector<CostAndStep> out(poses.size());
  const int per_pose = ThreadsPerPose(poses.size());
  ParallelFor(static_cast<int>(poses.size()), options_.num_threads, [&](int i) {
    out[i] = EvaluateOne(poses[i], level, lambda, per_pose);
  });
  return out;
}

CostAndStep PhotometricHostSolver::EvaluateOne(const Rigid3d& pose, int level,
                                               double lambda,
                                               int num_threads) const {
  REGNET_CHECK(level >= 0 && level < NumLevels())
      << "no level " << level << " (the problem has " << NumLevels() << ")";
  const LevelEval e = FromSums(
      AccumulateLevel(*host_levels_[level], pose, true, num_threads), true);
  CostAndStep c;
  c.num_valid = e.num_valid;
  c.valid = e.num_valid >= options_.min_valid_pixels;
  if (!c.valid) return c;
  c.cost = e.cost;
  c.hessian = e.hessian;
  c.gradient = e.gradient;
  c.step = DampedStep(e.hessian, e.gradient, lambda, options_.damping);
  return c;
}

double PhotometricHostSolver::EvaluateCost(const Rigid3d& pose, int level,
                                           int* num_valid) const {
  REGNET_CHECK(level >= 0 && level < NumLevels()) << "no level " << level;
  const LevelEval e = FromSums(
      AccumulateLevel(*host_levels_[level], pose, false, options_.num_threads),
      false);
  if (num_valid != nullptr) *num_valid = e.num_valid;
  return e.cost;
}

std::vector<PhotometricTerm> PhotometricHostSolver::Terms(const Rigid3d& pose,
                                                          int level) const {
  REGNET_CHECK(level >= 0 && level < NumLevels()) << "no level " << level;
  const HostLevel& l = *host_levels_[level];
  const PoseF t = ToPoseF(pose);
  std::vector<PhotometricTerm> out(l.num_points);
  ChunkTerms terms;
  for (int c0 = 0; c0 < l.num_points; c0 += kChunk) {
    ComputeChunk(l, t, c0, true, &terms);
    for (int i = 0; i < kChunk && c0 + i < l.num_points; ++i) {
      PhotometricTerm& term = out[c0 + i];
      term.x = l.pixel[c0 + i] % l.width0;
      term.y = l.pixel[c0 + i] / l.width0;
      term.valid = terms.valid[i] != 0.0f;
      term.residual = terms.rows[6][i];
      for (int a = 0; a < 6; ++a) term.jacobian(a) = terms.rows[a][i];
    }
  }
  return out;
}

namespace {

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

}  // namespace

bool PhotometricHostSolver::SolveOneLevel(int li, int threads, Rigid3d* pose,
                                          RegistrationSummary* s) const {
  const RegistrationOptions& o = options_;
  const HostLevel& level = *host_levels_[li];
  LevelEval cur = FromSums(AccumulateLevel(level, *pose, true, threads), true);
  if (cur.num_valid < o.min_valid_pixels) {
    StopTooFewValidPixels(li, 0, "", cur.num_valid, o.min_valid_pixels, s);
    return false;
  }
  // The current pose always has enough valid pixels: the start was checked
  // above and a candidate is accepted only with enough.
  LmStrategy strategy(o);
  Vector6d step = strategy.ComputeStep(cur.hessian, cur.gradient);
  bool converged = false;
  for (int it = 0; it < o.iterations_per_level && !converged; ++it) {
    const Rigid3d new_pose = PerturbLeft(step, *pose);
    // The last iteration of a level needs only the candidate's cost.
    const bool need_step = it + 1 < o.iterations_per_level;
    const LevelEval cand = FromSums(
        AccumulateLevel(level, new_pose, need_step, threads), need_step);
    const double lambda = strategy.lambda();
    const double step_norm = step.norm();
    const LmStepVerdict verdict =
        strategy.Update(cur.cost, cand.cost, cand.num_valid, step_norm);
    ++s->num_iterations;
    if (o.record_iterations) {
      IterationRecord r;
      r.level = li;
      r.iteration = it;
      r.cost = cur.cost;
      r.new_cost = verdict.accepted ? cand.cost : cur.cost;
      r.lambda = lambda;
      r.step_norm = step_norm;
      r.num_valid = cand.num_valid;
      r.accepted = verdict.accepted;
      s->iterations.push_back(r);
    }
    if (verdict.accepted) {
      *pose = new_pose;
      cur.cost = cand.cost;
      cur.num_valid = cand.num_valid;
      if (need_step) {
        cur.hessian = cand.hessian;
        cur.gradient = cand.gradient;
      }
    }
    if (verdict.too_few_valid_pixels) {
      StopTooFewValidPixels(li, it, "the step leaves ", cand.num_valid,
                            o.min_valid_pixels, s);
      return false;
    }
    if (need_step) step = strategy.ComputeStep(cur.hessian, cur.gradient);
    converged = verdict.converged;
  }
  s->final_cost = cur.cost;
  s->termination =
      converged ? TerminationType::kConverged : TerminationType::kMaxIterations;
  return true;
}

Rigid3d PhotometricHostSolver::SolveLevels(const Rigid3d& init, int first_level,
                                           int last_level, int threads,
                                           RegistrationSummary* summary) const {
  RegistrationSummary s;
  Rigid3d pose = init;
  const auto cost_at = [&](const Rigid3d& p) {
    return FromSums(
               AccumulateLevel(*host_levels_[last_level], p, false, threads),
               false)
        .cost;
  };
  s.initial_cost = cost_at(init);
  bool active = true;  // not stopped by too few valid pixels
  for (int li = first_level; li <= last_level && active; ++li)
    active = SolveOneLevel(li, threads, &pose, &s);
  // Stopped early: the final cost at the finest level at the kept pose.
  if (!active) s.final_cost = cost_at(pose);
  if (summary != nullptr) *summary = std::move(s);
  return pose;
}

Rigid3d PhotometricHostSolver::Solve(const Rigid3d& init,
                                     RegistrationSummary* summary) const {
  return SolveLevels(init, 0, NumLevels() - 1, options_.num_threads, summary);
}

Rigid3d PhotometricHostSolver::SolveLevel(const Rigid3d& init, int level,
                                          RegistrationSummary* summary) const {
  REGNET_CHECK(level >= 0 && level < NumLevels())
      << "no level " << level << " (the solver has " << NumLevels() << ")";
  return SolveLevels(init, level, level, options_.num_threads, summary);
}

std::vector<Rigid3d> PhotometricHostSolver::SolveLevel(
    const std::vector<Rigid3d>& inits, int level,
    std::vector<RegistrationSummary>* summaries) const {
  REGNET_CHECK(level >= 0 && level < NumLevels())
      << "no level " << level << " (the solver has " << NumLevels() << ")";
  std::vector<Rigid3d> out(inits.size());
  if (summaries != nullptr) summaries->assign(inits.size(), {});
  const int per_pose = ThreadsPerPose(inits.size());
  ParallelFor(static_cast<int>(inits.size()), options_.num_threads, [&](int i) {
    out[i] = SolveLevels(inits[i], level, level, per_pose,
                         summaries != nullptr ? &(*summaries)[i] : nullptr);
  });
  return out;
}

}  // namespace regnet
