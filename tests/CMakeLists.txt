# Tests mirror the source tree. Real-data tests read ../shared (REGNET_SHARED_DIR
# overrides it) and skip when it is missing.
include(GoogleTest)

set(REGNET_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "The research data folder beside the checkout")

# regnet_add_test(NAME name SOURCES a.cc ... LIBS lib ... [LABELS l ...])
function(regnet_add_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} regnet_test_main)
  gtest_discover_tests(${T_NAME} DISCOVERY_TIMEOUT 120
                       PROPERTIES LABELS "${T_LABELS}")
endfunction()

add_library(regnet_test_main STATIC test_main.cc test_util.cc)
target_include_directories(regnet_test_main PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(regnet_test_main PUBLIC
  REGNET_SHARED_DIR="${REGNET_SHARED_DIR}"
  REGNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(regnet_test_main PUBLIC GTest::gtest regnet_core)

regnet_add_test(NAME core_basics_test
  SOURCES core/camera_test.cc core/progress_bar_test.cc core/parallel_test.cc
          core/fnv1a_test.cc
  LIBS regnet_core)

# Each module adds its suites below.

# H3: engine (SE3, warp, torch geometry, Jacobians, LM solver, conventional).
regnet_add_test(NAME core_geometry_test
  SOURCES core/se3_test.cc core/warp_test.cc
  LIBS regnet_core)
regnet_add_test(NAME core_engine_test
  SOURCES core/torch_geometry_test.cc core/jacobian_source_test.cc
          core/lm_solver_test.cc
  LIBS regnet_core)
# Issue 3 item 8: the fused host photometric solver (conventional's inference
# path) against the torch reference, and the shared pyramid.
regnet_add_test(NAME core_photometric_host_test
  SOURCES core/photometric_host_solver_test.cc
          core/photometric_pyramid_test.cc
  LIBS regnet_core)

# H4: metrics, distortions, classical baselines, regnet register.
regnet_add_test(NAME core_metrics_test
  SOURCES core/metrics_test.cc core/pose_distortion_test.cc
  LIBS regnet_core)
regnet_add_test(NAME core_classical_methods_test
  SOURCES core/classical_methods_test.cc
  LIBS regnet_core)
regnet_add_test(NAME core_real_data_registration_test
  SOURCES core/real_data_registration_test.cc
  LIBS regnet_core regnet_loaders)
regnet_add_test(NAME tools_register_command_test
  SOURCES tools/register_command_test.cc
  LIBS regnet_tools nlohmann_json::nlohmann_json)
regnet_add_test(NAME tools_train_command_test
  SOURCES tools/train_command_test.cc
  LIBS regnet_tools)

regnet_add_test(NAME viz_test
  SOURCES viz/color_map_test.cc viz/figure_test.cc viz/chart_test.cc
          viz/pair_warp_test.cc viz/point_cloud_test.cc viz/landscape_test.cc
  LIBS regnet_viz)

# H8: evaluation (convergence study, DeMoN errors, reports, resume / merge).
regnet_add_test(NAME core_evaluation_test
  SOURCES core/evaluation_test.cc
  LIBS regnet_core)

# H2: TUM RGB-D sequences and the plain directory format.
regnet_add_test(NAME loaders_tum_dataset_test
  SOURCES loaders/tum_dataset_test.cc
  LIBS regnet_loaders ${OpenCV_LIBS})
regnet_add_test(NAME loaders_directory_dataset_test
  SOURCES loaders/directory_dataset_test.cc
  LIBS regnet_loaders ${OpenCV_LIBS} PkgConfig::OIIO)

# H5: synthetic scenes, textures, renderer, generator.
regnet_add_test(NAME loaders_synth_test
  SOURCES loaders/synth_test.cc
  LIBS regnet_loaders ${OpenCV_LIBS})
# The texture filter, the ray caster and the co-visibility count have AVX2
# paths chosen at run time; on a CPU with AVX2 their tests and the recorded
# pixels run a second time on the SSE2 / scalar paths.
add_test(NAME loaders_synth_test.without_avx2
  COMMAND loaders_synth_test
    --gtest_filter=Texture.*:SynthRenderer.*:SynthGenerator.Covisible*:SynthGenerator.RendersTheRecordedPixels)
set_tests_properties(loaders_synth_test.without_avx2 PROPERTIES
  ENVIRONMENT REGNET_DISABLE_AVX2=1)
# The renderer and texture filter built from their portable branches (no SSE2)
# must render the recorded pixels too. The two files compiled here come before
# libregnet_loaders.a on the link line, so its copies of them are not used.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND
   CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(REGNET_SCALAR_SOURCES ${PROJECT_SOURCE_DIR}/loaders/synth_renderer.cc
                            ${PROJECT_SOURCE_DIR}/loaders/procedural_texture.cc)
  set_source_files_properties(${REGNET_SCALAR_SOURCES} PROPERTIES
    COMPILE_OPTIONS "-U__SSE2__")
  regnet_add_test(NAME loaders_synth_scalar_test
    SOURCES loaders/synth_scalar_test.cc ${REGNET_SCALAR_SOURCES}
    LIBS regnet_loaders ${OpenCV_LIBS})
endif()
regnet_add_test(NAME tools_synth_command_test
  SOURCES tools/synth_command_test.cc
  LIBS regnet_tools)

# H8: `regnet eval` and `regnet eval-merge`.
regnet_add_test(NAME tools_eval_command_test
  SOURCES tools/eval_command_test.cc
  LIBS regnet_tools nlohmann_json::nlohmann_json)

# H7: networks, training, learned methods.
regnet_add_test(NAME core_learning_test
  SOURCES core/feature_network_test.cc core/trainer_test.cc
  LIBS regnet_core regnet_loaders)
# Issue 7 item 3: per-pose feature-metric cost and LM step of a model.
regnet_add_test(NAME core_model_problem_test
  SOURCES core/model_problem_test.cc
  LIBS regnet_core)

# H1: DeMoN HDF5 codec, reader, writer (synthetic and the ../shared dev pairs).
regnet_add_test(NAME loaders_demon_test
  SOURCES loaders/demon_codec_test.cc loaders/demon_h5_test.cc
          loaders/demon_real_data_test.cc
  LIBS regnet_loaders hdf5::hdf5)
# The fuzz test compiles the DeMoN sources it needs itself instead of linking
# regnet_loaders / regnet_core (and so LibTorch, OpenCV, ...): scripts/test.sh builds
# it alone under AddressSanitizer (build-asan), and that must stay a handful of files.
add_executable(loaders_demon_fuzz_test
  loaders/demon_fuzz_test.cc test_main.cc test_util.cc
  ${PROJECT_SOURCE_DIR}/loaders/demon_codec.cc
  ${PROJECT_SOURCE_DIR}/loaders/demon_h5_dataset.cc
  ${PROJECT_SOURCE_DIR}/loaders/demon_h5_util.cc
  ${PROJECT_SOURCE_DIR}/loaders/demon_h5_writer.cc
  ${PROJECT_SOURCE_DIR}/core/camera.cc
  ${PROJECT_SOURCE_DIR}/core/file_util.cc)
target_include_directories(loaders_demon_fuzz_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(loaders_demon_fuzz_test PRIVATE
  REGNET_SHARED_DIR="${REGNET_SHARED_DIR}" REGNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(loaders_demon_fuzz_test PRIVATE GTest::gtest hdf5::hdf5
  PkgConfig::WEBP PkgConfig::LZ4 Eigen3::Eigen Threads::Threads)
gtest_discover_tests(loaders_demon_fuzz_test DISCOVERY_TIMEOUT 120
                     PROPERTIES LABELS fuzz)
regnet_add_test(NAME tools_convert_test
  SOURCES tools/convert_test.cc tools/info_command_test.cc
  LIBS regnet_tools nlohmann_json::nlohmann_json)

regnet_add_test(NAME tools_render_command_test
  SOURCES tools/render_command_test.cc
  LIBS regnet_tools regnet_viz)
# Issue 7 item 3: regnet landscape --model (feature-metric cost, learned Jacobian).
regnet_add_test(NAME tools_landscape_command_test
  SOURCES tools/landscape_command_test.cc
  LIBS regnet_tools regnet_viz)
