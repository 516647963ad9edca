# Installing the suite as a library: the static libraries of the engine,
# loaders and viz, their public headers under include/regnet/<folder>/, and the
# CMake package RegNet (find_package(RegNet CONFIG)) with one imported target
# RegNet::<name> per library. Two install components: `runtime` (the `regnet`
# executable and its on-demand libraries) and `dev` (libraries, headers,
# package); cmake/Packaging.cmake makes one Debian package of each.

include(CMakePackageConfigHelpers)

set(REGNET_INCLUDE_INSTALL_DIR "include/regnet" CACHE STRING
    "Where the public headers are installed, relative to the prefix")
set(REGNET_ARCHIVE_INSTALL_DIR "lib" CACHE STRING
    "Where the suite's static libraries are installed, relative to the prefix")
set(REGNET_CMAKE_INSTALL_DIR "lib/cmake/RegNet" CACHE STRING
    "Where the CMake package RegNet is installed, relative to the prefix")
set(CMAKE_INSTALL_DEFAULT_COMPONENT_NAME runtime)

# regnet_install_library(<target> <export name> [EXCLUDE <header>...]):
# installs the static library <target> as RegNet::<export name> and the
# headers of its folder (the current source folder) but the EXCLUDEd ones:
# headers that include a private dependency (LibTorch, VTK, HDF5), or whose
# code lives only in an on-demand library.
function(regnet_install_library target export_name)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "" "EXCLUDE")
  file(RELATIVE_PATH folder "${PROJECT_SOURCE_DIR}"
       "${CMAKE_CURRENT_SOURCE_DIR}")
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name})
  # A consumer writes the repository's include paths ("core/geometry/rigid3.h").
  target_include_directories(${target} PUBLIC
    $<INSTALL_INTERFACE:${REGNET_INCLUDE_INSTALL_DIR}>)
  install(TARGETS ${target} EXPORT RegNetTargets
    ARCHIVE DESTINATION ${REGNET_ARCHIVE_INSTALL_DIR} COMPONENT dev)
  file(GLOB headers RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}"
       "${CMAKE_CURRENT_SOURCE_DIR}/*.h")
  if(arg_EXCLUDE)
    list(REMOVE_ITEM headers ${arg_EXCLUDE})
  endif()
  install(FILES ${headers}
    DESTINATION ${REGNET_INCLUDE_INSTALL_DIR}/${folder} COMPONENT dev)
endfunction()

# The package: targets, version (compatible within a major version) and the
# config that finds the dependencies the targets name.
function(regnet_install_package)
  set(REGNET_LEARNED_LIBRARY_FILE
      "${CMAKE_SHARED_LIBRARY_PREFIX}regnet_learned${CMAKE_SHARED_LIBRARY_SUFFIX}")
  set(REGNET_EXR_LIBRARY_FILE
      "${CMAKE_SHARED_LIBRARY_PREFIX}regnet_exr${CMAKE_SHARED_LIBRARY_SUFFIX}")
  install(EXPORT RegNetTargets NAMESPACE RegNet::
    DESTINATION ${REGNET_CMAKE_INSTALL_DIR} COMPONENT dev)
  configure_package_config_file(
    "${PROJECT_SOURCE_DIR}/cmake/RegNetConfig.cmake.in"
    "${PROJECT_BINARY_DIR}/RegNetConfig.cmake"
    INSTALL_DESTINATION ${REGNET_CMAKE_INSTALL_DIR}
    PATH_VARS REGNET_LIBRARY_INSTALL_DIR REGNET_INCLUDE_INSTALL_DIR)
  write_basic_package_version_file(
    "${PROJECT_BINARY_DIR}/RegNetConfigVersion.cmake"
    VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
  install(FILES
    "${PROJECT_BINARY_DIR}/RegNetConfig.cmake"
    "${PROJECT_BINARY_DIR}/RegNetConfigVersion.cmake"
    DESTINATION ${REGNET_CMAKE_INSTALL_DIR} COMPONENT dev)
endfunction()
