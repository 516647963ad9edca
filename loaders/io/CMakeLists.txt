# regnet_io: the dataset interface, DeMoN HDF5 read / write, TUM RGB-D and
# plain directories. HDF5, WebP, LZ4 and OpenImageIO stay private.
add_library(regnet_io
  dataset.cc
  demon_codec.cc
  demon_h5_dataset.cc
  demon_h5_util.cc
  demon_h5_writer.cc
  directory_dataset.cc
  tum_dataset.cc
)
target_link_libraries(regnet_io
  PUBLIC regnet_geometry
  PRIVATE hdf5::hdf5_cpp hdf5::hdf5 PkgConfig::WEBP PkgConfig::LZ4
          PkgConfig::OIIO ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
