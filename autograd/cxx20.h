#pragma once
/// msp's headers need C++20 (concepts, std::type_identity_t, std::span, ...).
/// Included first by autograd/autograd.h, nn/nn.h and autograd/tensor.h (which
/// every autograd and nn header includes), so that a consumer compiled as
/// C++17 or older stops here with one clear message instead of dozens of
/// errors deep inside ops.h. io/cxx20.h and envs/cxx20.h are copies for the
/// layers that cannot include autograd/ (Note [one guard per root layer] in
/// envs/cxx20.h); selfplay/'s headers include this one.
///
/// Note [stop at the C++ standard]
/// GCC and Clang go on after an #error, and the errors that follow (48 of
/// them for nn/nn.h under GCC 12's -std=c++17, starting at
/// std::type_identity_t in factory.h) bury it. Including a header that does not exist is a fatal error in both, so the
/// second line stops the compilation at once; its file name repeats the
/// message. _MSVC_LANG is MSVC's __cplusplus without /Zc:__cplusplus.

#if defined(_MSVC_LANG)
#define MSP_CPLUSPLUS _MSVC_LANG
#else
#define MSP_CPLUSPLUS __cplusplus
#endif

#if MSP_CPLUSPLUS < 202002L
#error "msp needs C++20: compile with -std=c++20"
#include "msp needs C++20 (compile with -std=c++20)"
#endif

#undef MSP_CPLUSPLUS
