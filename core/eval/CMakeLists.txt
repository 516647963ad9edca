# regnet_eval: DeMoN's error metrics, the convergence study (runs, resume,
# merge) and its reports (JSON, Markdown, CSV).
add_library(regnet_eval
  evaluation.cc
  metrics.cc
)
target_link_libraries(regnet_eval
  PUBLIC regnet_methods
  PRIVATE nlohmann_json::nlohmann_json)
