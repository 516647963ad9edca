# Google Benchmark programs. Speed and memory targets are measured here, never in
# unit tests. Each module adds its benchmarks below.

# The synthetic pair generator throughput.
add_executable(synth_bench synth_bench.cc)
target_link_libraries(synth_bench PRIVATE regnet_synth regnet_io benchmark::benchmark)

# Milliseconds per pair of conventional, opencv-rgbd and open3d
# (docs/BENCHMARKS.md).
add_executable(registration_bench registration_bench.cc)
target_link_libraries(registration_bench PRIVATE regnet_eval regnet_io
  benchmark::benchmark)
if(NOT REGNET_SHARED_DIR)
  set(REGNET_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared")
endif()
target_compile_definitions(registration_bench PRIVATE
  REGNET_SHARED_DIR="${REGNET_SHARED_DIR}")

# The conventional method's point budget against accuracy
# (docs/BENCHMARKS.md).
add_executable(point_budget_bench point_budget_bench.cc)
target_link_libraries(point_budget_bench PRIVATE regnet_eval regnet_nn regnet_io)
target_compile_definitions(point_budget_bench PRIVATE
  REGNET_SHARED_DIR="${REGNET_SHARED_DIR}")
