# regnet_loaders: DeMoN HDF5 read/write, TUM RGB-D, plain directories, and the
# synthetic scene generator. HDF5, WebP, LZ4 and OpenImageIO stay private.
add_library(regnet_loaders
  dataset.cc
)
target_include_directories(regnet_loaders PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(regnet_loaders
  PUBLIC regnet_core
  PRIVATE hdf5::hdf5_cpp hdf5::hdf5 PkgConfig::WEBP PkgConfig::LZ4
          PkgConfig::OIIO ${OpenCV_LIBS} nlohmann_json::nlohmann_json
)
