# regnet_methods: every registration method (conventional, the classical
# baselines, compositions) behind one interface, and the registry that creates
# them by name. No LibTorch: the learned methods are created through
# LearnedLibrary (learned_library.h), which opens libregnet_learned.so on
# first use.
add_library(regnet_methods
  classical_methods.cc
  conventional_method.cc
  learned_library.cc
  open3d_method.cc
  composed_method.cc
  registration_method.cc
  registration_verdict.cc
)
target_link_libraries(regnet_methods
  PUBLIC regnet_solver regnet_nn
  PRIVATE ${OpenCV_LIBS} Open3D::Open3D)
# learned_methods.h declares code of libregnet_learned.so only: reach it
# through CreateRegistrationMethod.
regnet_install_library(regnet_methods methods EXCLUDE learned_methods.h)

# libregnet_learned.so: the learned methods, core/nn's LibTorch code and the
# entry point LearnedLibrary is opened through. It is written beside the
# `regnet` executable, where LearnedLibraryPath() finds it in the build tree;
# installed, it lives in REGNET_LIBRARY_INSTALL_DIR. The static libraries it
# links are hidden (--exclude-libs) so that it keeps its own copies whether it
# is opened with dlopen or linked by a test; --no-undefined keeps it complete.
add_library(regnet_learned SHARED
  learned_methods.cc
  learned_library_entry.cc
)
target_link_libraries(regnet_learned
  PRIVATE regnet_nn_torch regnet_nn regnet_solver ${TORCH_LIBRARIES})
target_link_options(regnet_learned PRIVATE
  LINKER:--exclude-libs,ALL LINKER:--no-undefined)
set_target_properties(regnet_learned PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
target_compile_definitions(regnet_methods PRIVATE
  REGNET_LEARNED_LIBRARY_NAME="$<TARGET_FILE_NAME:regnet_learned>"
  REGNET_LEARNED_LIBRARY_DIR="${REGNET_LIBRARY_RELATIVE_DIR}")
install(TARGETS regnet_learned
  LIBRARY DESTINATION ${REGNET_LIBRARY_INSTALL_DIR} COMPONENT runtime)
