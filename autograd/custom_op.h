#pragma once
/// Writing an autograd op outside msp: everything an op needs, in one
/// header, with the names a user calls (docs/custom-ops.md walks through a
/// complete op; examples/custom_op_gradcheck is one, checked by gradcheck).
///
/// An op is one function: check the shapes, compute the value as an
/// evaluated Matrix<T>, and return BasicTensor<T>::make_result(name, value,
/// {&a, &b}, backward), where backward is
///   [captures](const Matrix<T>& g, BackwardContext<T>& ctx) { ... }
/// with g the gradient of the loss with respect to the op's output. Inside it:
///   ctx.wants(k)          whether input k needs a gradient (skip the work if not);
///   ctx.in(k), ctx.out()  the inputs' and the output's values at forward time;
///   ctx.accumulate(k, gk) adds gk to input k's gradient; gk may have the op's
///                         broadcast shape, it is summed back to input k's shape;
///   ctx.buffer(k)         input k's gradient buffer (zero at first use) for
///                         sparse updates with +=.
/// Capture only evaluated matrices, scalars and shared_ptr to constant data:
/// never a BasicTensor (a cycle) or an Eigen expression (it dangles).
/// Broadcasting binary ops use shape_of, broadcast_shape and expand below.

#include "autograd/broadcast.h"
#include "autograd/error.h"
#include "autograd/gradcheck.h"
#include "autograd/tensor.h"

namespace autograd {

/// A 2-D shape: {rows, cols}.
using detail::Shape;

/// The shape of a tensor's value.
template <typename T>
Shape shape_of(const BasicTensor<T>& t) {
  return {t.value().rows(), t.value().cols()};
}

/// The shape a and b broadcast to (numpy's rule in 2-D: each dimension equal,
/// or 1 in one of them); ShapeError naming `op` and both shapes otherwise:
/// "my_op: a is [2 x 3] but b is [4 x 3]; shapes must match or broadcast".
using detail::broadcast_shape;

/// `m` repeated to shape `s`, a broadcast of m's shape (numpy's broadcast_to).
using detail::expand;

/// `g` summed back to shape `s` (the inverse of expand; accumulate does this
/// itself, so an op needs it only to reduce a gradient before other work).
using detail::sum_to;

// shape_str(rows, cols), "[rows x cols]", the shape format of every
// ShapeError, and the error types are autograd/error.h's, included above.

}  // namespace autograd
