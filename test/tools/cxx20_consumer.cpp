// A consumer of the one include docs/nn.md asks for, compiled (never linked)
// by test/tools/expect_cxx20_error.cmake as C++17, where it must stop at
// autograd/cxx20.h's #error, and as C++20, where it must compile.
#include "nn/nn.h"

int main() {
  nn::Linear layer(2, 3);
  return static_cast<int>(layer.forward(autograd::Tensor::zeros(1, 2)).rows()) - 1;
}
