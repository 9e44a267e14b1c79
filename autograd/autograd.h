#pragma once
/// The autograd layer in one include: tensors, ops, sparse ops, gradcheck,
/// allocator tuning.
/// Needs C++20 (autograd/cxx20.h).

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include "autograd/allocator.h"
#include "autograd/error.h"
#include "autograd/factory.h"
#include "autograd/gradcheck.h"
#include "autograd/ops.h"
#include "autograd/random.h"
#include "autograd/sparse.h"
#include "autograd/tensor.h"
