# regnet_solver: the Levenberg-Marquardt options and strategy, the photometric
# pyramid and the fused host solver of the conventional direct problem. No
# LibTorch.
add_library(regnet_solver
  lm_options.cc
  lm_strategy.cc
  photometric_host_solver.cc
  photometric_problem.cc
  photometric_pyramid.cc
  registration_summary.cc
)
target_link_libraries(regnet_solver
  PUBLIC regnet_geometry
  PRIVATE ${OpenCV_LIBS})
regnet_install_library(regnet_solver solver)
# The host solver's per-pixel loops select with ternaries; without
# FP-exception semantics (which nothing here uses) GCC if-converts and
# vectorises them. Results are unchanged (no reassociation, no contraction).
set_source_files_properties(photometric_host_solver.cc PROPERTIES
  COMPILE_OPTIONS "-fno-trapping-math")
