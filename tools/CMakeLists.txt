# The single `regnet` executable. Subcommands live in regnet_tools so tests can call
# them as functions.
add_library(regnet_tools
  command_util.cc
  convert_command.cc
  info_command.cc
  landscape_command.cc
  eval_command.cc
  pair_figure.cc
  regnet.cc
  register_command.cc
  render_command.cc
  synth_command.cc
  train_command.cc
  version_command.cc
)
target_compile_definitions(regnet_tools PRIVATE REGNET_VERSION="${PROJECT_VERSION}")
include(BuildInfo)
regnet_build_info_definitions(version_command.cc)
target_link_libraries(regnet_tools
  PUBLIC regnet_eval regnet_nn regnet_io regnet_synth regnet_viz
  PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json
)

add_executable(regnet main.cc)
target_link_libraries(regnet PRIVATE regnet_tools)
