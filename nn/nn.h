#pragma once
/// The nn layer in one include: modules, initialisation, functional ops and
/// losses, distributions, optimizers, and the whole autograd layer under them
/// (tensors, every op, sparse ops, gradcheck, the allocator tuning), so that
/// the example of docs/nn.md needs this include alone.

#include "autograd/cxx20.h"  // first: a consumer built as C++17 stops there

#include "autograd/autograd.h"
#include "nn/activation.h"
#include "nn/checkpoint.h"
#include "nn/distributions.h"
#include "nn/dropout.h"
#include "nn/embedding.h"
#include "nn/functional.h"
#include "nn/init.h"
#include "nn/linear.h"
#include "nn/lstm.h"
#include "nn/module.h"
#include "nn/module_dict.h"
#include "nn/module_list.h"
#include "nn/normalization.h"
#include "nn/optim/adam.h"
#include "nn/optim/adamw.h"
#include "nn/optim/optimizer.h"
#include "nn/optim/rmsprop.h"
#include "nn/optim/scheduler.h"
#include "nn/optim/sgd.h"
#include "nn/safetensors.h"
#include "nn/sequential.h"
