#!/usr/bin/env python3
"""The device's float K0 and x K1 fits beyond x = 0.5 (docs/physics.md B; include/lava_forecast/core/bessel.hpp).

Fits sqrt(x) e^x K0(x) and sqrt(x) e^x K1(x) as polynomials of degree 10 in u = 1/x over [0, 2] (Chebyshev
interpolation, mpmath's chebyfit of its besselk), then evaluates them by Horner's rule in float32 arithmetic on
[0.5, 40] against the exact functions. Needs python3-mpmath. Prints the coefficients, lowest power first.
"""
import struct

import mpmath as mp

mp.mp.dps = 30
FROM, DEGREE = mp.mpf("0.5"), 10


def f32(v):
    return struct.unpack("f", struct.pack("f", float(v)))[0]


def scaled(order):
    def g(u):
        if u == 0:
            return mp.sqrt(mp.pi / 2)
        x = 1 / u
        return mp.e**x * mp.sqrt(x) * mp.besselk(order, x)
    return g


for name, order in (("K0", 0), ("x K1", 1)):
    g = scaled(order)
    coeffs, err = mp.chebyfit(g, [0, 1 / FROM], DEGREE + 1, error=True)  # highest power first
    c32 = [f32(c) for c in coeffs]
    worst = 0.0
    for i in range(4001):
        x = FROM + (40 - FROM) * (mp.mpf(i) / 4000) ** 2
        u, acc = f32(1 / x), c32[0]
        for c in c32[1:]:
            acc = f32(mp.mpf(acc) * u + c)
        worst = max(worst, abs(acc / g(1 / x) - 1))
    print(f"{name}: fit {float(err / g(1 / FROM)):.2e} relative (at most), float32 Horner {float(worst):.2e}")
    print("  " + ", ".join("%.9g" % float(c) for c in reversed(coeffs)))
