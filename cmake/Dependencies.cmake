# Every third-party dependency of the project, found in one place. All come from
# Debian 12 packages; scripts/install_deps.sh installs the matching -dev packages.

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# The OpenCV and VTK components are named once: RegNetConfig.cmake finds the same.
set(REGNET_OPENCV_COMPONENTS core imgproc imgcodecs features2d calib3d rgbd)
# IOGeometry is required: Debian's OpenCV viz module references VTK::IOGeometry, and
# without it generation fails on VTK::jsoncpp (TOOLCHAIN.md).
set(REGNET_VTK_COMPONENTS
  CommonCore CommonDataModel CommonColor FiltersGeneral FiltersSources RenderingCore
  RenderingOpenGL2 RenderingContext2D RenderingContextOpenGL2 RenderingFreeType
  RenderingAnnotation InteractionStyle ChartsCore ViewsContext2D IOImage ImagingCore
  IOGeometry IOPLY IOExport IOExportGL2PS RenderingGL2PSOpenGL2)
find_package(OpenCV 4 REQUIRED COMPONENTS ${REGNET_OPENCV_COMPONENTS})
find_package(VTK 9 REQUIRED COMPONENTS ${REGNET_VTK_COMPONENTS})
find_package(HDF5 REQUIRED COMPONENTS C CXX)
# OpenImageIO through pkg-config: its CMake config also demands the oiiotool
# binaries (openimageio-tools), which the library does not need.
find_package(Torch REQUIRED)
find_package(Open3D REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

find_package(PkgConfig REQUIRED)
pkg_check_modules(WEBP REQUIRED IMPORTED_TARGET libwebp)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

if(REGNET_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(REGNET_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
