# Tests mirror the source tree. Real-data tests read ../shared (REGNET_SHARED_DIR
# overrides it) and skip when it is missing.
include(GoogleTest)

set(REGNET_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "The research data folder beside the checkout")

# regnet_add_test(NAME name SOURCES a.cc ... LIBS lib ... [LABELS l ...])
function(regnet_add_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} regnet_test_main)
  gtest_discover_tests(${T_NAME} DISCOVERY_TIMEOUT 120
                       PROPERTIES LABELS "${T_LABELS}")
endfunction()

add_library(regnet_test_main STATIC test_main.cc test_util.cc)
target_include_directories(regnet_test_main PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(regnet_test_main PUBLIC
  REGNET_SHARED_DIR="${REGNET_SHARED_DIR}"
  REGNET_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(regnet_test_main PUBLIC GTest::gtest regnet_core)

regnet_add_test(NAME core_basics_test
  SOURCES core/camera_test.cc core/progress_bar_test.cc core/parallel_test.cc
  LIBS regnet_core)

# Each module adds its suites below.
