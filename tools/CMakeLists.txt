# `regnet` is a launcher: it answers `help` (command_list.cc)
# and opens a command library for every command. The subcommands live in
# regnet_tools so tests can call them as functions; the command libraries are
# regnet_tools behind an entry point (*_entry.cc), written beside the
# executable and installed in REGNET_LIBRARY_INSTALL_DIR with the learned
# library.
add_library(regnet_command_list STATIC command_list.cc)
target_include_directories(regnet_command_list PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)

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
         regnet_command_list
  PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json
)

# The two command libraries take from regnet_tools only the commands their
# entry point lists (and what those use): libregnet_data_commands.so runs
# info, convert and synth; libregnet_commands.so the rest.
foreach(commands regnet_data_commands regnet_commands)
  string(REPLACE "regnet_" "" entry ${commands})
  add_library(${commands} SHARED ${entry}_entry.cc)
  target_link_libraries(${commands} PRIVATE regnet_tools)
  target_link_options(${commands} PRIVATE
    LINKER:--exclude-libs,ALL LINKER:--no-undefined)
  set_target_properties(${commands} PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
endforeach()

add_executable(regnet main.cc)
target_link_libraries(regnet PRIVATE regnet_command_list regnet_util)
target_compile_definitions(regnet PRIVATE
  REGNET_COMMANDS_LIBRARY_NAME="$<TARGET_FILE_NAME:regnet_commands>"
  REGNET_DATA_COMMANDS_LIBRARY_NAME="$<TARGET_FILE_NAME:regnet_data_commands>"
  REGNET_LIBRARY_DIR="${REGNET_LIBRARY_RELATIVE_DIR}")
# The commands open libregnet_learned.so and libregnet_exr.so on demand: build
# the libraries with the executable, but link none of them.
add_dependencies(regnet regnet_data_commands regnet_commands regnet_learned
  regnet_exr)
install(TARGETS regnet
  RUNTIME DESTINATION ${REGNET_BIN_INSTALL_DIR} COMPONENT runtime)
install(TARGETS regnet_data_commands regnet_commands
  LIBRARY DESTINATION ${REGNET_LIBRARY_INSTALL_DIR} COMPONENT runtime)
