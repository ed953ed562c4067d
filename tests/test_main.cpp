#include <gtest/gtest.h>

#include "nn/gemm.h"

int main(int argc, char** argv) {
  edac::nn::init_kernel_thread();
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
