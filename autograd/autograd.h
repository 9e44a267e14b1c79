#pragma once
/// The autograd layer in one include: tensors, ops, sparse ops, gradcheck.

#include "autograd/error.h"
#include "autograd/gradcheck.h"
#include "autograd/ops.h"
#include "autograd/sparse.h"
#include "autograd/tensor.h"
