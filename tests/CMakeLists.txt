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
  # Any suite may read an EXR depth file (libregnet_exr.so is small).
  add_dependencies(${T_NAME} regnet_exr)
  gtest_discover_tests(${T_NAME} DISCOVERY_TIMEOUT 120
                       PROPERTIES LABELS "${T_LABELS}")
endfunction()

add_library(regnet_test_main STATIC test_main.cc test_util.cc)
target_include_directories(regnet_test_main PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(regnet_test_main PUBLIC
  REGNET_SHARED_DIR="${REGNET_SHARED_DIR}"
  REGNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(regnet_test_main PUBLIC GTest::gtest regnet_util)
# Test binaries live outside the executable's folder: test_main.cc points
# REGNET_LEARNED_LIBRARY and REGNET_EXR_LIBRARY at the build tree's on-demand
# libraries unless they are set.
target_compile_definitions(regnet_test_main PRIVATE
  REGNET_LEARNED_LIBRARY_FILE="$<TARGET_FILE:regnet_learned>"
  REGNET_EXR_LIBRARY_FILE="$<TARGET_FILE:regnet_exr>")

# One suite per library; a suite links only the libraries it tests (and
# LibTorch and libregnet_learned.so only where it includes the engine's
# internal torch headers). Suites that run learned methods through
# CreateRegistrationMethod open libregnet_learned.so on demand and depend on
# it being built.
regnet_add_test(NAME core_util_test
  SOURCES core/util/file_util_test.cc core/util/fnv1a_test.cc
          core/util/parallel_test.cc core/util/progress_bar_test.cc
          core/util/dynamic_library_test.cc core/util/malloc_tuning_test.cc
          core/util/string_util_test.cc
          core/util/temporary_files_test.cc
          core/util/zip_integrity_test.cc
  LIBS regnet_util)
regnet_add_test(NAME core_geometry_test
  SOURCES core/geometry/camera_test.cc core/geometry/image_ops_test.cc
          core/geometry/pose_distortion_test.cc core/geometry/se3_test.cc
          core/geometry/trajectory_test.cc core/geometry/warp_test.cc
  LIBS regnet_geometry)
regnet_add_test(NAME core_solver_test
  SOURCES core/solver/lm_strategy_test.cc
          core/solver/photometric_host_solver_test.cc
          core/solver/photometric_pyramid_test.cc
  LIBS regnet_solver regnet_methods)
regnet_add_test(NAME core_nn_test
  SOURCES core/nn/conv_layer_test.cc core/nn/distributed_test.cc
          core/nn/feature_network_test.cc
          core/nn/jacobian_source_test.cc
          core/nn/model_problem_test.cc core/nn/regnet_model_test.cc
          core/nn/torch_geometry_test.cc
          core/nn/torch_lm_solver_test.cc
          core/nn/torch_photometric_problem_test.cc core/nn/trainer_test.cc
          core/nn/weight_average_test.cc
  LIBS regnet_learned regnet_nn regnet_methods regnet_synth ${TORCH_LIBRARIES})
regnet_add_test(NAME core_methods_test
  SOURCES core/methods/classical_methods_test.cc
          core/methods/composed_method_test.cc
          core/methods/learned_library_test.cc
          core/methods/registration_verdict_test.cc
          core/methods/real_data_registration_test.cc
  LIBS regnet_methods regnet_eval regnet_io regnet_synth)
add_dependencies(core_methods_test regnet_learned)
regnet_add_test(NAME core_eval_test
  SOURCES core/eval/eval_html_test.cc core/eval/eval_input_test.cc
          core/eval/eval_json_test.cc
          core/eval/eval_merge_test.cc core/eval/eval_options_test.cc
          core/eval/eval_pair_file_test.cc
          core/eval/eval_report_test.cc core/eval/eval_run_test.cc
          core/eval/eval_summary_test.cc core/eval/eval_trial_test.cc
          core/eval/metrics_test.cc
  LIBS regnet_eval)
# The fuzz tests of the files the suite reads back: eval folders and model
# files.
regnet_add_test(NAME core_eval_folder_fuzz_test
  SOURCES core/eval/eval_folder_fuzz_test.cc
  LIBS regnet_eval
  LABELS fuzz)
regnet_add_test(NAME core_nn_model_fuzz_test
  SOURCES core/nn/regnet_model_fuzz_test.cc
  LIBS regnet_learned regnet_nn ${TORCH_LIBRARIES}
  LABELS fuzz)

regnet_add_test(NAME loaders_io_test
  SOURCES loaders/io/demon_codec_test.cc loaders/io/demon_h5_test.cc
          loaders/io/demon_real_data_test.cc
          loaders/io/directory_dataset_test.cc loaders/io/exr_depth_test.cc
          loaders/io/tum_dataset_test.cc
  LIBS regnet_io hdf5::hdf5 ${OpenCV_LIBS} PkgConfig::OIIO)
# The fuzz test links only regnet_io (no LibTorch, OpenCV's heavy modules,
# VTK).
regnet_add_test(NAME loaders_demon_fuzz_test
  SOURCES loaders/io/demon_fuzz_test.cc
  LIBS regnet_io hdf5::hdf5
  LABELS fuzz)
regnet_add_test(NAME loaders_text_fuzz_test
  SOURCES loaders/io/text_fuzz_test.cc
  LIBS regnet_io ${OpenCV_LIBS}
  LABELS fuzz)

regnet_add_test(NAME loaders_synth_test
  SOURCES loaders/synth/procedural_texture_test.cc
          loaders/synth/synth_generator_test.cc
          loaders/synth/synth_renderer_test.cc
          loaders/synth/synth_scene_test.cc
  LIBS regnet_synth regnet_io ${OpenCV_LIBS})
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
# libregnet_synth.a on the link line, so its copies of them are not used.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND
   CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(REGNET_SCALAR_SOURCES ${PROJECT_SOURCE_DIR}/loaders/synth/synth_renderer.cc
                            ${PROJECT_SOURCE_DIR}/loaders/synth/procedural_texture.cc)
  set_source_files_properties(${REGNET_SCALAR_SOURCES} PROPERTIES
    COMPILE_OPTIONS "-U__SSE2__")
  regnet_add_test(NAME loaders_synth_scalar_test
    SOURCES loaders/synth/synth_scalar_test.cc ${REGNET_SCALAR_SOURCES}
    LIBS regnet_synth ${OpenCV_LIBS})
endif()

regnet_add_test(NAME viz_test
  SOURCES viz/chart_test.cc viz/color_map_test.cc viz/display_test.cc
          viz/figure_output_test.cc viz/figure_test.cc
          viz/landscape_test.cc viz/pair_warp_test.cc viz/point_cloud_test.cc
  LIBS regnet_viz regnet_eval)

regnet_add_test(NAME tools_test
  SOURCES tools/command_list_test.cc tools/command_test_util.cc
          tools/command_util_test.cc
          tools/convert_command_test.cc tools/eval_command_test.cc
          tools/info_command_test.cc tools/landscape_command_test.cc
          tools/register_command_test.cc tools/render_command_test.cc
          tools/synth_command_test.cc tools/train_command_test.cc
          tools/version_command_test.cc
  LIBS regnet_tools regnet_learned CLI11::CLI11 nlohmann_json::nlohmann_json
       ${TORCH_LIBRARIES})
# The signal tests run the built executable.
add_dependencies(tools_test regnet)
target_compile_definitions(tools_test PRIVATE
  REGNET_BINARY="$<TARGET_FILE:regnet>")

# The `regnet` executable maps LibTorch only for learned methods and
# training, and names a missing libregnet_learned.so.
add_test(NAME tools_libtorch_on_demand
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools/libtorch_on_demand_test.sh
          $<TARGET_FILE:regnet>)

# No include runs from a lower library to a higher one; LibTorch stays in
# the files of libregnet_learned.so.
add_test(NAME layering
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_layering.sh)

# report.html of a small synthetic evaluation in headless Chromium: no console
# errors, every image decodes, the charts are not blank. Skipped without
# Chromium or an X display (and xvfb-run).
add_test(NAME report_html_in_chromium
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/test_report_html.sh
          $<TARGET_FILE:regnet> ${CMAKE_CURRENT_BINARY_DIR}/report_html)
set_tests_properties(report_html_in_chromium PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS browser)

# PDF and SVG figures of `regnet render` and `regnet eval` without DISPLAY,
# validated with pdftoppm and xmllint.
add_test(NAME vector_figures
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_figures.sh $<TARGET_FILE:regnet>)
