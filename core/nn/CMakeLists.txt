# regnet_nn: the networks (U-Net features, Jacobian prediction, depth basis),
# the batched LibTorch LM solver, model files, the model problem and training.
# LibTorch is private: the public headers (regnet_model.h, model_problem.h,
# trainer.h, network_config.h, torch_photometric_problem.h, distributed.h)
# speak Eigen and plain types; the *_network.h, jacobian_source.h, torch_*.h,
# regnet_model_torch.h and distributed_torch.h headers are internal to the
# engine and its tests.
add_library(regnet_nn
  depth_network.cc
  distributed.cc
  feature_network.cc
  jacobian_network.cc
  jacobian_source.cc
  model_problem.cc
  network_config.cc
  regnet_model.cc
  torch_geometry.cc
  torch_lm_solver.cc
  torch_photometric_problem.cc
  trainer.cc
)
target_link_libraries(regnet_nn
  PUBLIC regnet_solver
  PRIVATE ${TORCH_LIBRARIES})
# c10d's Gloo process group (exported by libtorch_cpu) is declared only where
# the build defines USE_C10D_GLOO; its headers come from libgloo-dev.
set_source_files_properties(distributed.cc PROPERTIES
  COMPILE_DEFINITIONS USE_C10D_GLOO)
