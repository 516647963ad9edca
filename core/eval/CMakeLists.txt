# regnet_eval_folder: what an evaluation directory holds, without running any
# method: the options, DeMoN's error metrics, the pair files and their checks,
# the summaries, the reports (JSON, Markdown, CSV) and merging. It links no
# method (hence no LibTorch), so its tests and fuzzing build under the
# sanitizers.
add_library(regnet_eval_folder
  eval_input.cc
  eval_json.cc
  eval_merge.cc
  eval_options.cc
  eval_pair_file.cc
  eval_report.cc
  eval_summary.cc
  metrics.cc
)
# nlohmann_json is public: eval_json.h speaks its types. The methods' headers
# are used for their plain types only.
target_link_libraries(regnet_eval_folder
  PUBLIC regnet_solver nlohmann_json::nlohmann_json)

# regnet_eval: the convergence study (trials of a pair, runs over data files,
# resume) with the registered methods.
add_library(regnet_eval
  eval_run.cc
  eval_trial.cc
)
target_link_libraries(regnet_eval PUBLIC regnet_eval_folder regnet_methods)
