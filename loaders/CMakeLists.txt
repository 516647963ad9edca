# regnet_loaders: DeMoN HDF5 read/write, TUM RGB-D, plain directories, and the
# synthetic scene generator. HDF5, WebP, LZ4 and OpenImageIO stay private.
add_library(regnet_loaders
  dataset.cc
  demon_codec.cc
  demon_h5_dataset.cc
  demon_h5_util.cc
  demon_h5_writer.cc
  directory_dataset.cc
  procedural_texture.cc
  synth_generator.cc
  synth_renderer.cc
  synth_scene.cc
  tum_dataset.cc
)
target_include_directories(regnet_loaders PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(regnet_loaders
  PUBLIC regnet_core
  PRIVATE hdf5::hdf5_cpp hdf5::hdf5 PkgConfig::WEBP PkgConfig::LZ4
          PkgConfig::OIIO ${OpenCV_LIBS} nlohmann_json::nlohmann_json
)
