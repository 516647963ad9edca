# What `regnet version` prints about the build, fixed at configure time: the git
# commit of the source tree ("unknown" outside git) and the versions of the
# libraries cmake/Dependencies.cmake found. regnet_build_info_definitions() gives
# them to one source file as compile definitions, so a change recompiles only it.

find_package(Git QUIET)
set(REGNET_GIT_COMMIT "unknown")
if(GIT_FOUND)
  execute_process(
    COMMAND ${GIT_EXECUTABLE} rev-parse --short=12 HEAD
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    OUTPUT_VARIABLE _regnet_commit
    OUTPUT_STRIP_TRAILING_WHITESPACE
    ERROR_QUIET
    RESULT_VARIABLE _regnet_git_result)
  if(_regnet_git_result EQUAL 0 AND _regnet_commit)
    set(REGNET_GIT_COMMIT "${_regnet_commit}")
  endif()
endif()

# "name=version;..." in the order `regnet version` lists them; "unknown" where a
# package reported no version.
set(REGNET_LIBRARY_VERSIONS "")
foreach(_pair
    "LibTorch|${Torch_VERSION}" "OpenCV|${OpenCV_VERSION}" "VTK|${VTK_VERSION}"
    "HDF5|${HDF5_VERSION}" "OpenImageIO|${OIIO_VERSION}"
    "Open3D|${Open3D_VERSION}" "Eigen|${Eigen3_VERSION}")
  string(REPLACE "|" ";" _parts "${_pair}")
  list(GET _parts 0 _name)
  list(LENGTH _parts _n)
  set(_version "unknown")
  if(_n GREATER 1)
    list(GET _parts 1 _version)
  endif()
  if(REGNET_LIBRARY_VERSIONS)
    string(APPEND REGNET_LIBRARY_VERSIONS ",")
  endif()
  string(APPEND REGNET_LIBRARY_VERSIONS "${_name}=${_version}")
endforeach()
message(STATUS "regnet ${PROJECT_VERSION}, commit ${REGNET_GIT_COMMIT}: "
               "${REGNET_LIBRARY_VERSIONS}")

function(regnet_build_info_definitions source)
  set_property(SOURCE ${source} APPEND PROPERTY COMPILE_DEFINITIONS
    REGNET_GIT_COMMIT="${REGNET_GIT_COMMIT}"
    REGNET_LIBRARY_VERSIONS="${REGNET_LIBRARY_VERSIONS}")
endfunction()
