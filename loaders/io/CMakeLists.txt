# regnet_io: the dataset interface, DeMoN HDF5 read / write, TUM RGB-D and
# plain directories. HDF5, WebP, LZ4 and OpenCV stay private; OpenImageIO is
# linked only into libregnet_exr.so, opened on the first EXR depth file
# (exr_depth.h).
add_library(regnet_io
  dataset.cc
  demon_codec.cc
  demon_h5_dataset.cc
  demon_h5_util.cc
  demon_h5_writer.cc
  directory_dataset.cc
  exr_depth.cc
  tum_dataset.cc
)
target_link_libraries(regnet_io
  PUBLIC regnet_geometry
  PRIVATE hdf5::hdf5_cpp hdf5::hdf5 PkgConfig::WEBP PkgConfig::LZ4
          ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
target_compile_definitions(regnet_io PRIVATE
  REGNET_EXR_LIBRARY_NAME="$<TARGET_FILE_NAME:regnet_exr>"
  REGNET_EXR_LIBRARY_DIR="${REGNET_LIBRARY_RELATIVE_DIR}")
# demon_h5_util.h speaks HDF5's C types: internal to the DeMoN reader and
# writer.
regnet_install_library(regnet_io io EXCLUDE demon_h5_util.h)

# libregnet_exr.so: the EXR depth codec on OpenImageIO, written beside the
# `regnet` executable and installed with the other on-demand libraries.
add_library(regnet_exr SHARED exr_depth_oiio.cc)
target_link_libraries(regnet_exr PRIVATE regnet_geometry PkgConfig::OIIO)
target_link_options(regnet_exr PRIVATE
  LINKER:--exclude-libs,ALL LINKER:--no-undefined)
set_target_properties(regnet_exr PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
install(TARGETS regnet_exr
  LIBRARY DESTINATION ${REGNET_LIBRARY_INSTALL_DIR} COMPONENT runtime)
