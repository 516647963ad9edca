cmake_minimum_required(VERSION 3.22)
# C is needed by HDF5's C component and VTK's MPI check (TOOLCHAIN.md).
project(regnet VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(REGNET_BUILD_TESTS "Build the GoogleTest suites" ON)
option(REGNET_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(REGNET_SANITIZE
  "Build with AddressSanitizer and UndefinedBehaviorSanitizer (scripts/test.sh)"
  OFF)

# Install layout: the libraries `regnet` opens on demand (its commands, and
# the learned library that links LibTorch) live in REGNET_LIBRARY_INSTALL_DIR;
# the executable finds them at REGNET_LIBRARY_RELATIVE_DIR from its own folder
# (e.g. ../lib/regnet), and beside itself in the build tree.
set(REGNET_BIN_INSTALL_DIR "bin" CACHE STRING
    "Where the regnet executable is installed, relative to the prefix")
set(REGNET_LIBRARY_INSTALL_DIR "lib/regnet" CACHE STRING
    "Where regnet's on-demand libraries are installed, relative to the prefix")
file(RELATIVE_PATH REGNET_LIBRARY_RELATIVE_DIR
     "${CMAKE_INSTALL_PREFIX}/${REGNET_BIN_INSTALL_DIR}"
     "${CMAKE_INSTALL_PREFIX}/${REGNET_LIBRARY_INSTALL_DIR}")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

if(REGNET_SANITIZE)
  # -O1 with line tables only (-g1), after the build type's flags: symbolized
  # stacks at a fraction of the compile time of -O2 -g. No vptr check: it needs
  # the typeinfo of every class called through a pointer, and ModelProblem's
  # lives in libregnet_learned.so, which the commands open on demand and do not
  # link.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr
                      -fno-sanitize-recover=undefined -fno-omit-frame-pointer
                      -O1 -g1)
  add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(Dependencies)
include(RegNetInstall)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# Executables load only the shared libraries they use: a test of Eigen-only code
# should not pay for loading LibTorch, VTK and Open3D at start-up.
add_link_options(-Wl,--as-needed)

add_subdirectory(core)
add_subdirectory(loaders)
add_subdirectory(viz)
add_subdirectory(tools)
regnet_install_package()
include(Packaging)

if(REGNET_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(REGNET_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
