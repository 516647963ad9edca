# regnet_util: errors, files, strings, hashing, parallel-for, progress bars,
# malloc tuning, temporaries removed on signals, libraries opened on demand.
add_library(regnet_util
  dynamic_library.cc
  file_util.cc
  fnv1a.cc
  malloc_tuning.cc
  parallel.cc
  progress_bar.cc
  string_util.cc
  temporary_files.cc
  zip_integrity.cc
)
target_include_directories(regnet_util PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(regnet_util PUBLIC Threads::Threads ${CMAKE_DL_LIBS})
regnet_install_library(regnet_util util)
