# regnet_loaders: DeMoN HDF5 read/write, TUM RGB-D, plain directories, and the
# synthetic scene generator. HDF5, WebP, LZ4 and OpenImageIO stay private.
add_library(regnet_loaders
  cpu_dispatch.cc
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
# Eight-lane paths of the texture filter and the ray caster: files built for
# AVX2 and called only where the CPU has it (cpu_dispatch.h). No FMA and no
# contraction, so they give the bits of the SSE2 paths.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND
   CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(REGNET_AVX2_SOURCES procedural_texture_avx2.cc synth_avx2.cc)
  target_sources(regnet_loaders PRIVATE ${REGNET_AVX2_SOURCES})
  set_source_files_properties(${REGNET_AVX2_SOURCES} PROPERTIES
    COMPILE_OPTIONS "-mavx2;-mno-fma;-ffp-contract=off")
  target_compile_definitions(regnet_loaders PRIVATE REGNET_HAVE_AVX2_PATHS)
endif()
target_include_directories(regnet_loaders PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(regnet_loaders
  PUBLIC regnet_core
  PRIVATE hdf5::hdf5_cpp hdf5::hdf5 PkgConfig::WEBP PkgConfig::LZ4
          PkgConfig::OIIO ${OpenCV_LIBS} nlohmann_json::nlohmann_json
)
