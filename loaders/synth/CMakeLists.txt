# regnet_synth: the synthetic scene generator, its procedural textures and its
# ray-casting renderer with their SIMD lanes.
add_library(regnet_synth
  cpu_dispatch.cc
  procedural_texture.cc
  synth_generator.cc
  synth_renderer.cc
  synth_scene.cc
)
# Eight-lane paths of the texture filter and the ray caster: files built for
# AVX2 and called only where the CPU has it (cpu_dispatch.h). No FMA and no
# contraction, so they give the bits of the SSE2 paths.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND
   CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(REGNET_AVX2_SOURCES procedural_texture_avx2.cc synth_avx2.cc)
  target_sources(regnet_synth PRIVATE ${REGNET_AVX2_SOURCES})
  set_source_files_properties(${REGNET_AVX2_SOURCES} PROPERTIES
    COMPILE_OPTIONS "-mavx2;-mno-fma;-ffp-contract=off")
  target_compile_definitions(regnet_synth PRIVATE REGNET_HAVE_AVX2_PATHS)
endif()
target_link_libraries(regnet_synth
  PUBLIC regnet_geometry
  PRIVATE ${OpenCV_LIBS})
# The SIMD lanes and kernels are internal to the renderer.
regnet_install_library(regnet_synth synth EXCLUDE
  simd_lanes.h synth_kernels.h texture_lanes.h)
