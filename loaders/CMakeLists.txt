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
# The eight-lane texture filter: one file built for AVX2 and called only where
# the CPU has it (Texture::SampleQuads). No FMA and no contraction, so it gives
# the bits of the SSE2 filter.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND
   CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_sources(regnet_loaders PRIVATE procedural_texture_avx2.cc)
  set_source_files_properties(procedural_texture_avx2.cc PROPERTIES
    COMPILE_OPTIONS "-mavx2;-mno-fma;-ffp-contract=off")
  target_compile_definitions(regnet_loaders PRIVATE REGNET_TEXTURE_AVX2)
endif()
target_include_directories(regnet_loaders PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(regnet_loaders
  PUBLIC regnet_core
  PRIVATE hdf5::hdf5_cpp hdf5::hdf5 PkgConfig::WEBP PkgConfig::LZ4
          PkgConfig::OIIO ${OpenCV_LIBS} nlohmann_json::nlohmann_json
)
