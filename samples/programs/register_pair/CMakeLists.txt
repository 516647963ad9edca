# register_pair against an installed RegNet:
#   cmake -S samples/programs/register_pair -B build-register_pair \
#     -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.22)
project(register_pair LANGUAGES CXX)

find_package(RegNet CONFIG REQUIRED)

add_executable(register_pair register_pair.cc)
target_compile_features(register_pair PRIVATE cxx_std_17)
target_link_libraries(register_pair PRIVATE RegNet::methods RegNet::eval
                                            RegNet::io)
# The learned methods (regnet, regnet-nj, learned-feature) run in the
# installed libregnet_learned.so, opened on demand.
target_compile_definitions(register_pair PRIVATE
  REGNET_LEARNED_LIBRARY_PATH="${RegNet_LEARNED_LIBRARY}")
