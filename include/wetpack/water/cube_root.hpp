// The cube root the laws use (the authors' conduction area V_br^(2/3) and the rupture distance
// V_br^(1/3)), inline: the same number as std::cbrt of the GNU C library on x86-64 for every
// positive or negative normal double, at a fifth of its instructions (glibc's cbrt spends most
// of them in the out-of-line frexp and ldexp calls it makes).
//
// The arithmetic is that of glibc's dbl-64 cbrt (sysdeps/ieee754/dbl-64/s_cbrt.c, unchanged
// since 1997): x = m 2^e with m in [0.5, 1), a degree-6 polynomial u ≈ m^(1/3), one Halley step
// u (u³ + 2m) / (2u³ + m), times 2^((e mod 3)/3), scaled by 2^(e/3) (C's truncating division
// and remainder). Here the splitting and the scaling are bit operations instead of calls, which
// is exact for normal numbers (zero, subnormals, infinities and NaN go to std::cbrt). The test
// "cube_root is std::cbrt bit for bit" checks it against the library on a sweep of values; on a
// C library whose cbrt differs (another libm, or a correctly rounded one), that test fails and
// the results move by an ulp of the cube root: then call std::cbrt here.
#pragma once
#include <bit>
#include <cmath>
#include <cstdint>

namespace wetpack::water {

inline double cube_root(double x) {
  const auto bits = std::bit_cast<std::uint64_t>(x);
  const int biased = static_cast<int>((bits >> 52) & 0x7ff);
  if (biased == 0 || biased == 0x7ff)
    return std::cbrt(x); // ±0, subnormal, ±inf, NaN
  // |x| = m 2^e, m in [0.5, 1) (frexp).
  const int e = biased - 1022;
  const double m = std::bit_cast<double>((bits & 0x000fffffffffffffULL) | (1022ULL << 52));
  const double u =
      0.354895765043919860 +
      (1.50819193781584896 +
       (-2.11499494167371287 +
        (2.44693122563534430 +
         (-1.83469277483613086 + (0.784932344976639262 - 0.145263899385486377 * m) * m) * m) *
            m) *
           m) *
          m;
  const double u3 = u * u * u;
  constexpr double cbrt2 = 1.2599210498948731648, cbrt4 = 1.5874010519681994748;
  constexpr double factor[5] = {1.0 / cbrt4, 1.0 / cbrt2, 1.0, cbrt2, cbrt4};
  const double y = u * (u3 + 2.0 * m) / (2.0 * u3 + m) * factor[2 + e % 3];
  // y 2^(e/3) with the sign of x (ldexp): |e/3| ≤ 341, so 2^(e/3) and the product are normal.
  const auto scale = std::bit_cast<double>(static_cast<std::uint64_t>(1023 + e / 3) << 52);
  return (x > 0.0 ? y : -y) * scale;
}

} // namespace wetpack::water
