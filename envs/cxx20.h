#pragma once
/// envs's copy of msp's C++20 guard (autograd/cxx20.h, Note [stop at the C++
/// standard]): included first by every public header of envs/, so that a
/// consumer compiled as C++17 or older stops here with one clear message
/// instead of errors deep in the first header that needs C++20.
///
/// Note [one guard per root layer]
/// io, autograd and envs depend on nothing of ours, and must not start to for
/// four lines of preprocessor: each carries its own copy of the guard
/// (io/cxx20.h, autograd/cxx20.h, envs/cxx20.h), the layers above include a
/// dependency's (selfplay/ includes autograd/cxx20.h). The copies are
/// identical from #if to #endif; test/tools/expect_cxx20_error.cmake checks
/// it, and that each public header of envs/, io/ and selfplay/ included alone
/// stops at the guard under C++17 and compiles under C++20.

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
