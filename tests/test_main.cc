#include <gtest/gtest.h>

#include <cstdlib>

int main(int argc, char** argv) {
  // The on-demand libraries of this build tree (FindOnDemandLibrary looks
  // beside the executable, and test binaries live elsewhere).
  setenv("REGNET_LEARNED_LIBRARY", REGNET_LEARNED_LIBRARY_FILE, 0);
  setenv("REGNET_EXR_LIBRARY", REGNET_EXR_LIBRARY_FILE, 0);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
