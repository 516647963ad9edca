# regnet_nn: the torch-free part of core/nn, for code that prepares, describes
# or drives models without running them: network configurations, ModelInfo,
# the training options and pair sources (train_options.cc), the rendezvous
# options of data-parallel training (distributed.cc).
add_library(regnet_nn
  distributed.cc
  model_info.cc
  network_config.cc
  train_options.cc
)
target_link_libraries(regnet_nn PUBLIC regnet_solver)
# Installed: regnet_nn and the headers of the torch-free interfaces that
# core/methods/learned_library.h speaks (model_problem.h, regnet_model.h,
# trainer.h); not the engine's internal headers.
regnet_install_library(regnet_nn nn EXCLUDE
  conv_layer.h depth_network.h distributed_torch.h feature_network.h jacobian_network.h
  jacobian_source.h regnet_model_torch.h torch_geometry.h torch_lm_solver.h
  torch_photometric_problem.h weight_average.h)

# regnet_nn_torch: the networks (U-Net features, Jacobian prediction, depth
# basis), the batched LibTorch LM solver, model files, the model problem and
# training. Its objects go into libregnet_learned.so (core/methods), the one
# library that links LibTorch. The public headers (regnet_model.h,
# model_problem.h, trainer.h, network_config.h, torch_photometric_problem.h)
# speak Eigen and plain types; the *_network.h, jacobian_source.h, torch_*.h
# and regnet_model_torch.h headers are internal to the engine and its tests.
add_library(regnet_nn_torch OBJECT
  conv_layer.cc
  depth_network.cc
  distributed_torch.cc
  feature_network.cc
  jacobian_network.cc
  jacobian_source.cc
  model_problem.cc
  regnet_model.cc
  torch_geometry.cc
  torch_lm_solver.cc
  torch_photometric_problem.cc
  trainer.cc
  weight_average.cc
)
target_link_libraries(regnet_nn_torch
  PUBLIC regnet_nn
  PRIVATE ${TORCH_LIBRARIES})
# c10d's Gloo process group (exported by libtorch_cpu) is declared only where
# the build defines USE_C10D_GLOO; its headers come from libgloo-dev.
set_source_files_properties(distributed_torch.cc PROPERTIES
  COMPILE_DEFINITIONS USE_C10D_GLOO)
# The one-pass Jacobian must round as the tensor expression does: no fused
# multiply-add contraction (the default on targets with FMA in the baseline).
set_source_files_properties(jacobian_source.cc PROPERTIES
  COMPILE_OPTIONS -ffp-contract=off)
