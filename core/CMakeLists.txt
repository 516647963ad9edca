# regnet_core: geometry, warping, residuals, Jacobians, the LM solver, networks,
# training, metrics, registration methods and classical baselines. Never VTK or HDF5.
add_library(regnet_core
  camera.cc
  conventional_method.cc
  jacobian_source.cc
  lm_solver.cc
  photometric_host_solver.cc
  photometric_pyramid.cc
  se3.cc
  torch_geometry.cc
  warp.cc
  depth_network.cc
  feature_network.cc
  jacobian_network.cc
  learned_methods.cc
  model_problem.cc
  network_config.cc
  regnet_model.cc
  trainer.cc
  evaluation.cc
  file_util.cc
  fnv1a.cc
  metrics.cc
  pose_distortion.cc
  classical_methods.cc
  open3d_method.cc
  malloc_tuning.cc
  parallel.cc
  progress_bar.cc
  registration_method.cc
  registration_summary.cc
)
target_include_directories(regnet_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(regnet_core
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE ${OpenCV_LIBS} nlohmann_json::nlohmann_json
)
# LibTorch is PUBLIC only for the few internal torch headers that tests include;
# public headers of core speak Eigen and plain types.
target_link_libraries(regnet_core PUBLIC ${TORCH_LIBRARIES})
target_link_libraries(regnet_core PRIVATE Open3D::Open3D)
# The host photometric solver's per-pixel loops select with ternaries; without
# FP-exception semantics (which nothing here uses) GCC if-converts and
# vectorises them. Results are unchanged (no reassociation, no contraction).
set_source_files_properties(photometric_host_solver.cc PROPERTIES
  COMPILE_OPTIONS "-fno-trapping-math")
