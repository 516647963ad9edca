# regnet_eval: DeMoN's error metrics, the convergence study (runs, resume,
# merge), the pair files of an evaluation folder and their checks, and the
# reports (JSON, Markdown, CSV, HTML).
add_library(regnet_eval
  eval_html.cc
  eval_input.cc
  eval_json.cc
  eval_merge.cc
  eval_options.cc
  eval_pair_file.cc
  eval_report.cc
  eval_run.cc
  eval_summary.cc
  eval_trial.cc
  metrics.cc
)
# nlohmann_json is public: eval_json.h speaks its types.
target_link_libraries(regnet_eval
  PUBLIC regnet_methods nlohmann_json::nlohmann_json)
regnet_install_library(regnet_eval eval)
