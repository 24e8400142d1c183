// A code section compiled for AVX-512F whatever the build's flags (the callers choose it at run
// time with __builtin_cpu_supports), with floating-point contraction off: AVX-512F has fused
// multiply-adds, and every lane must be the scalar arithmetic bit for bit. GCC 12's AVX-512
// intrinsics (_mm512_sqrt_pd, _mm512_max_pd, …) pass _mm512_undefined_pd() as an unused
// pass-through operand, which -Wuninitialized reports: a false positive in the compiler's own
// header, silenced inside the section only. GCC on x86-64 only (WETPACK_AVX512_SECTIONS).
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#include <immintrin.h>
#define WETPACK_AVX512_SECTIONS 1
#define WETPACK_AVX512_BEGIN                                                                       \
  _Pragma("GCC push_options") _Pragma("GCC target(\"avx512f\")")                                   \
      _Pragma("GCC optimize(\"fp-contract=off\")") _Pragma("GCC diagnostic push")                  \
          _Pragma("GCC diagnostic ignored \"-Wuninitialized\"")                                    \
              _Pragma("GCC diagnostic ignored \"-Wmaybe-uninitialized\"")
#define WETPACK_AVX512_END _Pragma("GCC diagnostic pop") _Pragma("GCC pop_options")
#endif
