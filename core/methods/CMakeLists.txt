# regnet_methods: every registration method (conventional, the learned ones,
# the classical baselines) behind one interface, and the registry that creates
# them by name.
add_library(regnet_methods
  classical_methods.cc
  conventional_method.cc
  learned_methods.cc
  open3d_method.cc
  composed_method.cc
  registration_method.cc
  registration_verdict.cc
)
target_link_libraries(regnet_methods
  PUBLIC regnet_solver
  PRIVATE regnet_nn ${TORCH_LIBRARIES} ${OpenCV_LIBS} Open3D::Open3D)
