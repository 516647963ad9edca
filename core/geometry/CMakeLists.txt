# regnet_geometry: rigid motions, SE(3), cameras, images and their grey levels,
# pairs, warping and pose distortions.
add_library(regnet_geometry
  camera.cc
  image_ops.cc
  pose_distortion.cc
  se3.cc
  trajectory.cc
  warp.cc
)
target_link_libraries(regnet_geometry
  PUBLIC regnet_util Eigen3::Eigen
  PRIVATE opencv_core opencv_imgproc)
regnet_install_library(regnet_geometry geometry)
