#!/usr/bin/env python3
"""Independent high-precision Mie reference values for tests/mie/mie_test.cpp.

Bohren & Huffman (1983) eq. 4.53 evaluated directly with mpmath's Bessel functions of
half-integer order at 50 significant digits (no recurrences, no log-derivatives, no
Wronskian shortcuts: a different route from core/mie/mie.cpp). Convention m = n + ik, k >= 0.

Run once (needs python3-mpmath; CI does not run it):
    python3 tests/mie/reference/mie_mpmath.py > tests/mie/reference/mie_mpmath.out
and paste the numbers into the test.
"""
import mpmath as mp

mp.mp.dps = 50


def psi(n, z):
    return mp.sqrt(mp.pi * z / 2) * mp.besselj(n + mp.mpf(1) / 2, z)


def eta(n, z):
    return mp.sqrt(mp.pi * z / 2) * mp.bessely(n + mp.mpf(1) / 2, z)


def coefficients(m, x, extra=25):
    x = mp.mpf(x)
    m = mp.mpc(m)
    nmax = int(x + 4 * mp.cbrt(x) + 2) + extra
    z = m * x
    a, b = [], []
    psi_x_prev, eta_x_prev, psi_z_prev = psi(0, x), eta(0, x), psi(0, z)
    for n in range(1, nmax + 1):
        px, ex, pz = psi(n, x), eta(n, x), psi(n, z)
        # Derivatives from psi_n' = psi_{n-1} - (n/z) psi_n (BH 4.44 recurrences).
        dpx = psi_x_prev - n / x * px
        dex = eta_x_prev - n / x * ex
        dpz = psi_z_prev - n / z * pz
        xi, dxi = px + 1j * ex, dpx + 1j * dex
        a.append((m * pz * dpx - px * dpz) / (m * pz * dxi - xi * dpz))
        b.append((pz * dpx - m * px * dpz) / (pz * dxi - m * xi * dpz))
        psi_x_prev, eta_x_prev, psi_z_prev = px, ex, pz
    return a, b


def efficiencies(m, x):
    a, b = coefficients(m, x)
    x = mp.mpf(x)
    qext = qsca = gsum = 0
    back = 0
    N = len(a)
    for i in range(N):
        n = i + 1
        qext += (2 * n + 1) * mp.re(a[i] + b[i])
        qsca += (2 * n + 1) * (abs(a[i]) ** 2 + abs(b[i]) ** 2)
        back += (2 * n + 1) * (-1) ** n * (a[i] - b[i])
        if i + 1 < N:
            gsum += n * (n + 2) / mp.mpf(n + 1) * mp.re(a[i] * mp.conj(a[i + 1]) + b[i] * mp.conj(b[i + 1]))
        gsum += (2 * n + 1) / mp.mpf(n * (n + 1)) * mp.re(a[i] * mp.conj(b[i]))
    qext *= 2 / x**2
    qsca *= 2 / x**2
    qback = abs(back) ** 2 / x**2
    g = 4 / x**2 * gsum / qsca
    return a, b, qext, qsca, qext - qsca, qback, g


def amplitudes(a, b, mu):
    mu = mp.mpf(mu)
    s1 = s2 = 0
    pi_prev, pi_n = mp.mpf(0), mp.mpf(1)
    for i in range(len(a)):
        n = i + 1
        tau = n * mu * pi_n - (n + 1) * pi_prev
        f = mp.mpf(2 * n + 1) / (n * (n + 1))
        s1 += f * (a[i] * pi_n + b[i] * tau)
        s2 += f * (a[i] * tau + b[i] * pi_n)
        pi_prev, pi_n = pi_n, ((2 * n + 1) * mu * pi_n - (n + 1) * pi_prev) / n
    return s1, s2


CASES = [
    # (label, m, x, angles in degrees)
    ("bh_1p55", mp.mpf("1.55"), 2 * mp.pi * mp.mpf("0.525") / mp.mpf("0.6328"), []),
    ("bubble_0p64_x10", mp.mpf("0.64"), 10, [0, 30, 90, 150, 180]),
    ("m0p5_x5", mp.mpf("0.5"), 5, []),
    ("near1_x1", 1 + mp.mpf("1e-6"), 1, []),
    ("near1_x100", 1 + mp.mpf("1e-6"), 100, [0, 90]),
    ("metal_10p10i_x1", mp.mpc("10", "10"), 1, [0, 90, 180]),
    ("water_k1e-3_x50", mp.mpc("1.33", "1e-3"), 50, []),
    ("tiny_k_x1000", mp.mpc("1.33", "1e-8"), 1000, []),
    ("small_x1e-6", mp.mpc("1.5", "0.01"), mp.mpf("1e-6"), [0, 90, 180]),
    ("small_x1e-3", mp.mpf("1.5"), mp.mpf("1e-3"), []),
    ("absorbing_1p5_1i_x1", mp.mpc("1.5", "1"), 1, [0, 30, 60, 90, 120, 150, 180]),
]

if __name__ == "__main__":
    for label, m, x, angles in CASES:
        a, b, qext, qsca, qabs, qback, g = efficiencies(m, x)
        print(f"{label}: m={mp.nstr(mp.mpc(m), 17)} x={mp.nstr(mp.mpf(x), 17)} terms={len(a)}")
        for name, v in (("qext", qext), ("qsca", qsca), ("qabs", qabs), ("qback", qback), ("g", g)):
            print(f"  {name} = {mp.nstr(v, 20)}")
        for deg in angles:
            mu = mp.cos(mp.radians(deg))
            if deg == 90:
                mu = mp.mpf(0)
            s1, s2 = amplitudes(a, b, mu)
            print(f"  theta={deg}: S1 = {mp.nstr(mp.re(s1), 18)} {mp.nstr(mp.im(s1), 18)}i"
                  f"  S2 = {mp.nstr(mp.re(s2), 18)} {mp.nstr(mp.im(s2), 18)}i")
        print(flush=True)
