#include "core/eval/eval_run.h"

#include <fnmatch.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <set>

#include "core/eval/eval_json.h"
#include "core/eval/eval_trial.h"
#include "core/util/check.h"
#include "core/util/parallel.h"
#include "core/util/progress_bar.h"

namespace regnet {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// One pair of one data file.
struct Item {
  size_t input;
  size_t pair;
};

void CheckInputs(const std::vector<EvaluationInput>& inputs) {
  REGNET_CHECK(!inputs.empty()) << "evaluation: no data files given";
  std::set<std::string> labels;
  for (const auto& in : inputs) {
    REGNET_CHECK(labels.insert(in.label).second)
        << "evaluation: two data files have the label '" << in.label
        << "' (file name without extension); rename one";
    REGNET_CHECK(static_cast<bool>(in.read_pair))
        << "evaluation: data file " << in.path << " has no reader";
  }
}

// The pairs matching options.pair_glob, in file then dataset order, and of
// those this shard's share.
std::vector<Item> SelectItems(const EvaluationOptions& options,
                              const std::vector<EvaluationInput>& inputs) {
  std::vector<Item> items;
  size_t selected = 0;
  for (size_t f = 0; f < inputs.size(); ++f) {
    for (size_t p = 0; p < inputs[f].pair_names.size(); ++p) {
      const std::string& name = inputs[f].pair_names[p];
      if (!options.pair_glob.empty() &&
          fnmatch(options.pair_glob.c_str(), name.c_str(), 0) != 0) {
        continue;
      }
      if (static_cast<int>(selected++ % options.shard_count) ==
          options.shard_index - 1) {
        items.push_back({f, p});
      }
    }
  }
  return items;
}

// Resume: the items without a sound pair file in out_dir. Every pair file
// already there is checked before any work (ReadPairFile). One that fails is
// recomputed when it is one of `items`, with a line on stderr naming it and
// why; any other stops the run, naming it. A sound file must come from this
// run's configuration and, when its data file is one of `inputs`, from that
// file's content and one of its pairs. `skipped` counts the items done.
std::vector<Item> ItemsToDo(const std::vector<Item>& items,
                            const std::vector<EvaluationInput>& inputs,
                            const json& config, const std::string& out_dir,
                            int* skipped) {
  std::map<std::string, size_t> item_by_path;
  for (size_t i = 0; i < items.size(); ++i) {
    const EvaluationInput& in = inputs[items[i].input];
    item_by_path[PairFilePath(out_dir, in.label,
                              in.pair_names[items[i].pair])] = i;
  }
  std::map<std::string, const EvaluationInput*> input_by_label;
  for (const auto& in : inputs) input_by_label[in.label] = &in;

  std::vector<bool> done(items.size(), false);
  *skipped = 0;
  for (const auto& path : ListPairFiles(out_dir)) {
    const auto item = item_by_path.find(path);
    PairFile d;
    try {
      d = ReadPairFile(path);
    } catch (const Error& e) {
      REGNET_CHECK(item != item_by_path.end())
          << e.what() << "; it is not one of the pairs this run evaluates, "
          << "so it cannot be recomputed: remove it";
      std::fprintf(stderr, "eval: recomputing %s\n", e.what());
      continue;
    }
    REGNET_CHECK(d.config == config)
        << path << " was written by a run with another configuration (this run "
        << "vs the file: " << ConfigDifference(config, d.config)
        << "); use another output directory or remove it";
    const auto in = input_by_label.find(d.file.label);
    if (in != input_by_label.end()) {
      const EvaluationInput& input = *in->second;
      REGNET_CHECK(d.file.hash == input.hash)
          << path << " was computed from " << d.file.path << " (" << d.file.hash
          << ") but " << input.path << " has hash " << input.hash;
      REGNET_CHECK(std::find(input.pair_names.begin(), input.pair_names.end(),
                             d.pair) != input.pair_names.end())
          << path << " holds pair '" << d.pair << "', which " << input.path
          << " does not have; remove it";
    }
    if (item != item_by_path.end()) {
      done[item->second] = true;
      ++*skipped;
    }
  }
  std::vector<Item> todo;
  for (size_t i = 0; i < items.size(); ++i) {
    if (!done[i]) todo.push_back(items[i]);
  }
  return todo;
}

// Sets of method instances (one instance per method, in options order) for
// the threads: a thread takes a set, evaluates a pair and puts it back; sets
// are created on demand, so there are at most as many as threads.
class MethodPool {
 public:
  using MethodSet = std::vector<std::unique_ptr<RegistrationMethod>>;

  // Creates the first set, so that a method that cannot be created (unknown,
  // no model, ...) fails before any work.
  explicit MethodPool(const EvaluationOptions& options)
      : options_(options),
        factory_(options.method_factory
                     ? options.method_factory
                     : MethodFactory(CreateRegistrationMethod)),
        method_options_(options.MethodOptionsForRun()) {
    pool_.push_back(MakeSet());
  }

  MethodSet Take() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!pool_.empty()) {
        MethodSet set = std::move(pool_.back());
        pool_.pop_back();
        return set;
      }
    }
    return MakeSet();
  }

  void Return(MethodSet set) {
    std::lock_guard<std::mutex> lock(mutex_);
    pool_.push_back(std::move(set));
  }

 private:
  MethodSet MakeSet() const {
    MethodSet set;
    for (const auto& name : options_.methods) {
      set.push_back(factory_(name, method_options_));
      REGNET_CHECK(set.back() != nullptr)
          << "evaluation: no method instance for '" << name << "'";
    }
    return set;
  }

  const EvaluationOptions& options_;
  const MethodFactory factory_;
  const MethodOptions method_options_;
  std::mutex mutex_;
  std::vector<MethodSet> pool_;
};

// Reads one pair, runs every method on it and returns its pair file.
PairFile EvaluateItem(const Item& it, const EvaluationInput& in,
                      const EvaluationOptions& options, const json& config,
                      const std::string& model_hash, MethodPool* pool) {
  MethodPool::MethodSet set = pool->Take();
  const ImagePair pair = in.read_pair(it.pair);
  REGNET_CHECK(pair.name == in.pair_names[it.pair])
      << in.path << ": pair " << it.pair << " reads as '" << pair.name
      << "', expected '" << in.pair_names[it.pair] << "'";
  std::vector<RegistrationMethod*> methods;
  for (auto& m : set) methods.push_back(m.get());
  PairFile out;
  out.records = EvaluatePair(pair, in.label, options, methods);
  pool->Return(std::move(set));
  out.config = config;
  out.file.label = in.label;
  out.file.path = in.path;
  out.file.hash = in.hash;
  out.model_path = options.model_path;
  out.model_hash = model_hash;
  out.pair = pair.name;
  return out;
}

}  // namespace

EvaluationReport RunEvaluation(const EvaluationOptions& options,
                               const std::vector<EvaluationInput>& inputs,
                               const std::string& out_dir) {
  options.Check();
  CheckInputs(inputs);
  const std::string model_hash =
      options.model_path.empty() ? "" : HashFile(options.model_path);
  const json config = ConfigJson(options, model_hash);
  int skipped = 0;
  const std::vector<Item> todo = ItemsToDo(SelectItems(options, inputs), inputs,
                                           config, out_dir, &skipped);
  MethodPool pool(options);

  fs::create_directories(fs::path(out_dir) / "pairs");
  for (const auto& in : inputs) {
    fs::create_directories(fs::path(out_dir) / "pairs" /
                           EvaluationFileName(in.label));
  }
  {
    ProgressBar bar("eval", static_cast<int64_t>(todo.size()), options.quiet);
    ParallelFor(static_cast<int>(todo.size()), options.num_jobs, [&](int i) {
      const EvaluationInput& in = inputs[todo[i].input];
      const PairFile pair_file =
          EvaluateItem(todo[i], in, options, config, model_hash, &pool);
      WritePairFile(pair_file, PairFilePath(out_dir, in.label, pair_file.pair));
      bar.SetMessage(pair_file.pair);
      bar.Increment();
    });
  }

  EvaluationReport report = LoadEvaluation(out_dir);
  report.pairs_evaluated = static_cast<int>(todo.size());
  report.pairs_skipped = skipped;
  WriteEvaluationReport(report, out_dir);
  return report;
}

}  // namespace regnet
