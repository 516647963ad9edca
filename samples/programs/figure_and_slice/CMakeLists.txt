# figure_and_slice against an installed RegNet:
#   cmake -S samples/programs/figure_and_slice -B build-figure_and_slice \
#     -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.22)
project(figure_and_slice LANGUAGES CXX)

find_package(RegNet CONFIG REQUIRED)

add_executable(figure_and_slice figure_and_slice.cc)
target_compile_features(figure_and_slice PRIVATE cxx_std_17)
target_link_libraries(figure_and_slice PRIVATE RegNet::methods RegNet::io
                                               RegNet::viz)
