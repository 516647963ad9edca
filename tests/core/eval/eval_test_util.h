#pragma once

// Pairs, data files and methods for the evaluation tests: a fronto-parallel
// plane whose errors are computed by hand, and test-local methods injected
// through the factory.

#include <Eigen/Geometry>
#include <atomic>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/eval/evaluation.h"
#include "core/geometry/se3.h"
#include "core/util/check.h"

namespace regnet {
namespace test {

// A fronto-parallel plane at z = 2 seen by a 40x30 camera with f = 40; v1 is v0
// moved by (tx, 0.1 tx, 0). A point shifted by dx in v1's frame moves by
// f * dx / z = 20 dx pixels, i.e. 50 dx % of the width.
inline ImagePair MakePair(const std::string& name, double tx,
                          float depth = 2.0f) {
  ImagePair p;
  p.name = name;
  PinholeCamera cam;
  cam.fx = cam.fy = 40.0;
  cam.cx = 20.0;
  cam.cy = 15.0;
  for (Frame* f : {&p.v0, &p.v1}) {
    f->image = ImageRgb8(40, 30, 3, 128);
    f->depth = ImageF(40, 30, 1, depth);
    f->camera = cam;
  }
  p.v1.cam_from_world =
      Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(tx, 0.1 * tx, 0.0));
  return p;
}

// Test-local methods (the evaluation takes them through the injected factory):
//   keep:   returns the start (final error = initial error)
//   oracle: returns the ground truth of the pair it is given
//   half:   moves the start halfway to the ground truth (rotation and
//           translation)
//   offset: ground truth moved by (0.05, 0, 0): 1 px = 2.5 % on MakePair's
//           plane
//   depth2: ground truth with twice v0's depth (mono mode)
//   throw:  throws from Register
class FakeMethod : public RegistrationMethod {
 public:
  FakeMethod(std::string name, std::atomic<int>* calls,
             std::atomic<int>* calls_with_depth)
      : name_(std::move(name)),
        calls_(calls),
        calls_with_depth_(calls_with_depth) {}
  std::string Name() const override { return name_; }
  bool RequiresDepth() const override { return false; }
  RegistrationResult Register(const ImagePair& pair,
                              const Rigid3d& init) override {
    if (calls_) ++*calls_;
    if (calls_with_depth_ && !pair.v0.depth.empty()) ++*calls_with_depth_;
    RegistrationResult r;
    const Rigid3d gt = pair.cam1_from_cam0();
    if (name_ == "keep") {
      r.cam1_from_cam0 = init;
    } else if (name_ == "oracle") {
      r.cam1_from_cam0 = gt;
    } else if (name_ == "half") {
      const Rigid3d delta = init * gt.Inverse();
      Vector6d xi;
      xi.head<3>() = 0.5 * delta.translation;
      xi.tail<3>() = 0.5 * SO3Log(delta.rotation);
      const Rigid3d half(SO3Exp(xi.tail<3>()), xi.head<3>());
      r.cam1_from_cam0 = half * gt;
    } else if (name_ == "offset") {
      r.cam1_from_cam0 = gt;
      r.cam1_from_cam0.translation.x() += 0.05;
    } else if (name_ == "depth2") {
      r.cam1_from_cam0 = gt;
      r.depth0 = ImageF(40, 30, 1, 4.0f);
    } else {
      throw std::runtime_error("fake failure");
    }
    return r;
  }

 private:
  std::string name_;
  std::atomic<int>* calls_;
  std::atomic<int>* calls_with_depth_;
};

// Creates the fake methods, counting their calls (and the calls that got
// depth) when asked.
inline MethodFactory FakeFactory(std::atomic<int>* calls = nullptr,
                                 std::atomic<int>* calls_with_depth = nullptr) {
  return [=](const std::string& name, const MethodOptions&) {
    static const std::set<std::string> known = {"keep",   "oracle", "half",
                                                "offset", "depth2", "throw"};
    REGNET_CHECK(known.count(name)) << "unknown fake method " << name;
    return std::unique_ptr<RegistrationMethod>(
        new FakeMethod(name, calls, calls_with_depth));
  };
}

// Options running the fake methods, seed 7, quietly.
inline EvaluationOptions FakeOptions(std::vector<std::string> methods,
                                     int trials) {
  EvaluationOptions o;
  o.methods = std::move(methods);
  o.num_trials = trials;
  o.seed = 7;
  o.quiet = true;
  o.method_factory = FakeFactory();
  return o;
}

inline std::vector<RegistrationMethod*> Raw(
    const std::vector<std::unique_ptr<RegistrationMethod>>& v) {
  std::vector<RegistrationMethod*> out;
  for (const auto& m : v) out.push_back(m.get());
  return out;
}

// One instance of every method of `o`, in order.
inline std::vector<std::unique_ptr<RegistrationMethod>> Instances(
    const EvaluationOptions& o) {
  std::vector<std::unique_ptr<RegistrationMethod>> v;
  for (const auto& m : o.methods) {
    v.push_back(o.method_factory(m, o.MethodOptionsForRun()));
  }
  return v;
}

// An in-memory data file whose reads are counted.
inline EvaluationInput MakeInput(const std::string& label,
                                 const std::vector<std::string>& names,
                                 std::atomic<int>* reads = nullptr) {
  EvaluationInput in;
  in.path = "/memory/" + label + ".h5";
  in.label = label;
  in.hash = "fnv1a64:" + label;
  in.pair_names = names;
  in.read_pair = [names, reads](size_t i) {
    if (reads) ++*reads;
    // Translation grows with the name's last digit so pairs differ.
    return MakePair(names[i], 0.05 + 0.03 * (names[i].back() - '0'));
  };
  return in;
}

// Two data files: "alpha" with five pairs (names with a '/'), "beta" with
// three.
inline std::vector<EvaluationInput> TwoFiles(
    std::atomic<int>* reads = nullptr) {
  return {MakeInput("alpha", {"a/0", "a/1", "a/2", "a/3", "a/4"}, reads),
          MakeInput("beta", {"b0", "b1", "b2"}, reads)};
}

}  // namespace test
}  // namespace regnet
