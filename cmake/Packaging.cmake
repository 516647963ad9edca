# Debian packages (`cpack -G DEB` in the build folder), installed under /usr:
#   regnet_<version>_amd64.deb      the runtime component: the `regnet`
#                                   executable and its on-demand libraries;
#                                   Depends from dpkg-shlibdeps
#   regnet-dev_<version>_amd64.deb  the dev component: the static libraries,
#                                   their headers and the CMake package, with
#                                   the -dev packages RegNetConfig.cmake finds

set(CPACK_PACKAGE_NAME regnet)
set(CPACK_PACKAGE_VENDOR "RegNet suite")
set(CPACK_PACKAGE_CONTACT "RegNet suite maintainers <regnet@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Direct image-to-image pose registration (RegNet) and its baselines")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_COMPONENTS_ALL runtime dev)
set(CPACK_COMPONENT_DEV_DEPENDS runtime)

set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_ENABLE_COMPONENT_DEPENDS ON)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME regnet)
# Without DISPLAY, rendering starts a private Xvfb (viz/display.h).
set(CPACK_DEBIAN_RUNTIME_PACKAGE_RECOMMENDS xvfb)
set(CPACK_DEBIAN_DEV_PACKAGE_NAME regnet-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
# What RegNetConfig.cmake finds: the -dev packages of the libraries the static
# libraries link (scripts/install_deps.sh has the same names).
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
    "cmake, pkg-config, libeigen3-dev, libopencv-dev, libopencv-contrib-dev, \
libvtk9-dev, libhdf5-dev, libopen3d-dev, libx11-dev, libwebp-dev, liblz4-dev, \
nlohmann-json3-dev")

include(CPack)
