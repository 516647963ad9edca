#pragma once

// Pairs, data files and methods for the evaluation tests: a fronto-parallel
// plane whose errors are computed by hand, and test-local methods injected
// through the factory.

#include <Eigen/Geometry>
#include <atomic>
#include <functional>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/eval/evaluation.h"
#include "core/geometry/se3.h"
#include "core/util/check.h"
#include "core/util/file_util.h"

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
      // The depth the refinement started from: 1 in the left half, 4 in the
      // right half.
      r.initial_depth0 = ImageF(40, 30, 1, 4.0f);
      for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 20; ++x) r.initial_depth0.at(x, y) = 1.0f;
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

// A change to the JSON of a pair file of FakeOptions({"half", "keep"}, 4) over
// pair "a/0" of "alpha", which the checks must refuse with a message holding
// `message`. `resign` writes a matching digest after the change, so that the
// check named by `name`, not the digest, must catch it.
struct BadPairEdit {
  std::string name;
  std::function<void(nlohmann::json*)> edit;
  std::string message;
  bool resign = true;
};

inline std::vector<BadPairEdit> BadPairEdits() {
  using nlohmann::json;
  return {
      {"empty trial list", [](json* j) { (*j)["trials"] = json::array(); },
       "holds 0 trials, expected 10"},
      {"method renamed", [](json* j) { (*j)["trials"][1]["method"] = "bogus"; },
       "method 'bogus'"},
      {"duplicated trial",
       [](json* j) { (*j)["trials"].push_back((*j)["trials"][2]); },
       "repeats method 'half' from start 1"},
      {"trial dropped", [](json* j) { (*j)["trials"].erase(3); },
       "holds 9 trials, expected 10"},
      {"pair renamed",
       [](json* j) {
         (*j)["pair"] = "a/9";
         for (auto& t : (*j)["trials"]) t["pair"] = "a/9";
       },
       "holds pair 'a/9'"},
      {"trial of another pair",
       [](json* j) { (*j)["trials"][4]["pair"] = "a/1"; },
       "trial entry 4 is of pair 'a/1'"},
      {"huge trial index",
       [](json* j) { (*j)["trials"][1]["trial"] = 1000000000000; },
       "trial must be \"identity\" or an index, got 1000000000000"},
      {"trial index past the run's trials",
       [](json* j) { (*j)["trials"][1]["trial"] = 4; },
       "outside the configuration's 0..3"},
      {"key deleted", [](json* j) { (*j)["trials"][0].erase("termination"); },
       "\"termination\" missing"},
      {"type changed",
       [](json* j) { (*j)["trials"][0]["final_error_pct"] = "0.5"; },
       "\"final_error_pct\" must be a number or null"},
      {"trials count changed", [](json* j) { (*j)["config"]["trials"] = -1; },
       "config \"trials\" must be an integer"},
      {"digest deleted", [](json* j) { j->erase("digest"); },
       "has no \"digest\"", false},
      {"number edited",
       [](json* j) {
         (*j)["trials"][1]["final_error_pct"] =
             (*j)["trials"][1]["final_error_pct"].get<double>() + 1.0;
       },
       "does not match its digest", false},
  };
}

// Applies `e` to the pair file at `path`.
inline void EditPairFile(const std::string& path, const BadPairEdit& e) {
  nlohmann::json j = nlohmann::json::parse(ReadFile(path));
  e.edit(&j);
  if (e.resign) j["digest"] = PairFileDigest(j);
  WriteFileAtomic(path, j.dump(1));
}

}  // namespace test
}  // namespace regnet
