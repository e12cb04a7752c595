#!/usr/bin/env python3
"""Fit and verify the firmware's float32 tanh (firmware/include/adp/activation.hpp).

The approximation is one odd rational function, its argument and its result
clamped:

    tanh(x) ~= clamp_1( xc P(t) / Q(t) ),   t = xc^2,   xc = x clamped to [-C, C],

P monic of degree a in t, Q of degree b, fitted on [0, R] (R = 9, C = 16).
Beyond R the quotient rises above 1 and the result clamp makes it exactly 1
(1 - tanh(9) = 3.0e-8). The C++ evaluates P and Q by Estrin's scheme,

    t2 = t * t
    p  = (p0 + p1 t) + t2 ((p2 + t2) + p3 t)
    q  = (q0 + q1 t) + t2 ((q2 + q3 t) + q4 t2)
    y  = (xc p) / q

1. Fit, in float64: linearised least squares (Sanathanan-Koerner: divide by
   the previous Q) with Lawson's multiplicative weights, iterated towards the
   minimax fit of the absolute error on [0, R]; the best iterate is kept. P is
   scaled to be monic and P, Q are rounded to float32.
2. Verify, emulating the C++ in numpy.float32 arithmetic, in two builds:
   host    every a * b + c rounded twice (x86-64 without FMA) and the exact
           clamps (a NaN goes through);
   target  the seven a * b + c that GCC contracts to VFMA on a Cortex-M4F/M7
           rounded once, and the clamps as the saturating fixed-point
           conversions (VCVT: argument to multiples of 2^-27, result to
           multiples of 2^-31, towards zero; a NaN gives 0).
   Checked: every float32 in [2^-12, C] (--quick: a 4M-point grid), tiny
   arguments, |x| >= C, the grids of tests/test_activation.cpp (error, oddness,
   range, the largest drop between neighbouring points, monotone on [-1, 1],
   exactly 1 on [10, 20]) and the logistic 0.5 + 0.5 tanh(x / 2); no pole of Q
   on [0, C].
3. Print the C++ block `namespace tanh_fit { ... }` as it stands in
   activation.hpp; --check HEADER compares it with the header's and fails on
   any difference.

Degrees: (4, 4) fits to 1.85e-8 in float64, well below the float32 rounding;
see --search for the other pairs.

Usage:  python3 tools/python/fit_tanh.py            fit (4, 4), verify every float, print the C++ block
        python3 tools/python/fit_tanh.py --quick    verify on grids only
        python3 tools/python/fit_tanh.py --quick --check firmware/include/adp/activation.hpp
        python3 tools/python/fit_tanh.py --fit-only --check firmware/include/adp/activation.hpp
                                                    (the fit and the comparison only, as ctest runs it)
        python3 tools/python/fit_tanh.py --search   float64 fit error per degree pair
"""

import argparse
import sys

import numpy as np

F32 = np.float32

BLOCK_BEGIN = "namespace tanh_fit {"
BLOCK_END = "}  // namespace tanh_fit"


# --------------------------------------------------------------------------
# float64 fit
# --------------------------------------------------------------------------

def fit_rational(a, b, c, nodes=8000, iterations=300):
    """Near-minimax x P(x^2)/Q(x^2) ~ tanh(x) on [0, c].

    Returns (max abs error, p, q, alternations): p, q ascending coefficients
    in t = x^2 with q[0] = 1."""
    k = np.arange(nodes)
    cheb = 0.5 * c * (1.0 - np.cos(np.pi * (k + 0.5) / nodes))
    x = np.unique(np.concatenate([cheb, np.linspace(0.0, c, nodes)]))
    f = np.tanh(x)
    s = (x / c) ** 2  # scaled variable in [0, 1] for conditioning
    vp = x[:, None] * s[:, None] ** np.arange(a + 1)
    vq = s[:, None] ** np.arange(1, b + 1)
    weight = np.full(x.size, 1.0 / x.size)
    q_prev = np.ones_like(x)
    best = None
    for _ in range(iterations):
        scale = np.sqrt(weight) / q_prev
        lhs = np.hstack([vp, -f[:, None] * vq]) * scale[:, None]
        sol, *_ = np.linalg.lstsq(lhs, f * scale, rcond=None)
        ps, qs = sol[:a + 1], np.concatenate([[1.0], sol[a + 1:]])
        qv = np.polynomial.polynomial.polyval(s, qs)
        if np.any(qv <= 0.0):
            raise RuntimeError(f"fit ({a}, {b}) on [0, {c}]: denominator has a zero in range")
        err = x * np.polynomial.polynomial.polyval(s, ps) / qv - f
        emax = np.abs(err).max()
        if best is None or emax < best[0]:
            best = (emax, ps.copy(), qs.copy(), err.copy())
        q_prev = qv
        weight = weight * np.abs(err)
        weight = np.maximum(weight / weight.sum(), 1e-15)
    emax, ps, qs, err = best
    scale_t = c ** (-2.0 * np.arange(max(a, b) + 1))
    return emax, ps * scale_t[:a + 1], qs * scale_t[:b + 1], alternations(err)


def alternations(err, frac=0.95):
    """Number of sign alternations among local extrema with |err| >= frac * max."""
    emax = np.abs(err).max()
    idx = [i for i in range(1, err.size - 1)
           if abs(err[i]) >= frac * emax and abs(err[i]) >= abs(err[i - 1]) and abs(err[i]) >= abs(err[i + 1])]
    for end in (0, err.size - 1):
        if abs(err[end]) >= frac * emax:
            idx.append(end)
    idx.sort()
    signs = [np.sign(err[i]) for i in idx]
    count = 1 if signs else 0
    for s0, s1 in zip(signs, signs[1:]):
        count += s0 != s1
    return count


# --------------------------------------------------------------------------
# float32 emulation of the C++ evaluation
# --------------------------------------------------------------------------

def fma32(u, v, w):
    """Correctly rounded float32 fused multiply-add (round to odd in float64, then to float32)."""
    u = np.asarray(u, np.float64)
    v = np.asarray(v, np.float64)
    w = np.asarray(w, np.float64)
    prod = u * v  # exact: 24 + 24 bits fit in 53
    s = prod + w
    bv = s - prod
    err = (prod - (s - bv)) + (w - bv)  # TwoSum: s + err == prod + w exactly
    inexact_even = (err != 0.0) & ((s.view(np.int64) & 1) == 0)
    s = np.where(inexact_even, np.nextafter(s, np.where(err > 0.0, np.inf, -np.inf)), s)
    return s.astype(F32)


def clamp_exact(x, lo, hi):
    """x > hi ? hi : x, then x < lo ? lo : x (branchless.hpp's clamp_nan_through off the Arm FPU)."""
    x = np.where(x > hi, hi, x)
    return np.where(x < lo, lo, x).astype(F32)


def clamp_fixed(x, fraction_bits):
    """VCVT.S32.F32 #n then VCVT.F32.S32 #n: towards zero to a multiple of 2^-n, saturating; NaN -> 0."""
    scale = float(2 ** fraction_bits)
    v = np.trunc(np.asarray(x, np.float64) * scale)
    v = np.where(np.isnan(v), 0.0, np.clip(v, -2.0 ** 31, 2.0 ** 31 - 1.0))
    return (v / scale + 0.0).astype(F32)  # + 0.0: the integer 0 converts to +0


class Approximation:
    """The float32 constants and the emulated evaluation of adp::fast_tanh."""

    BUILDS = ("host", "target")

    def __init__(self, p, q, fit_range, clamp):
        self.p = np.asarray(p, F32)
        self.q = np.asarray(q, F32)
        self.fit_range = F32(fit_range)
        self.clamp = F32(clamp)
        if self.p.size != 5 or self.q.size != 5:
            raise RuntimeError("the firmware's Estrin evaluation is written for degrees (4, 4)")
        if self.p[-1] != F32(1.0):
            raise RuntimeError("P must be monic")

    def quotient(self, xc, fused):
        """(xc P(t)) / Q(t) in activation.hpp's order; fused: the seven a * b + c rounded once."""
        def madd(u, v, w):  # u * v + w
            return fma32(u, v, w) if fused else (u * v + w).astype(F32)
        p0, p1, p2, p3, _ = self.p
        q0, q1, q2, q3, q4 = self.q
        t = (xc * xc).astype(F32)
        t2 = (t * t).astype(F32)
        pv = madd(t2, madd(p3, t, (p2 + t2).astype(F32)), madd(p1, t, p0))
        qv = madd(t2, madd(q4, t2, madd(q3, t, q2)), madd(q1, t, q0))
        return ((xc * pv).astype(F32) / qv).astype(F32)

    def tanh(self, x, build):
        x = np.asarray(x, F32)
        if build == "host":
            return clamp_exact(self.quotient(clamp_exact(x, -self.clamp, self.clamp), False), F32(-1.0), F32(1.0))
        return clamp_fixed(self.quotient(clamp_fixed(x, 27), True), 31)

    def logistic(self, x, build):
        x = np.asarray(x, F32)
        h = self.tanh((F32(0.5) * x).astype(F32), build)
        return (F32(0.5) + F32(0.5) * h).astype(F32)  # 0.5 * h is exact: fused == plain


def float_range(lo, hi):
    """Every float32 in [lo, hi] (0 <= lo < hi), in chunks."""
    lo_bits = int(np.array(lo, F32).view(np.uint32))
    hi_bits = int(np.array(hi, F32).view(np.uint32))
    step = 1 << 21
    for start in range(lo_bits, hi_bits + 1, step):
        yield np.arange(start, min(start + step, hi_bits + 1), dtype=np.uint32).view(F32)


def test_grid(lo, hi, n):
    """The grid of tests/test_activation.cpp: float(lo + (hi - lo) * i / (n - 1)) in double."""
    i = np.arange(n, dtype=np.float64)
    return (lo + (hi - lo) * i / (n - 1)).astype(F32)


def verify(approx, quick):
    """Measured figures per build."""
    out = {}
    for build in Approximation.BUILDS:
        r = {"max_err": 0.0, "argmax": 0.0, "max_y": -1.0, "points": 0}
        chunks = [np.linspace(2.0 ** -12, float(approx.clamp), 4_000_001).astype(F32)] if quick \
            else float_range(2.0 ** -12, approx.clamp)
        for x in chunks:
            y = approx.tanh(x, build)
            e = np.abs(y.astype(np.float64) - np.tanh(x.astype(np.float64)))
            i = int(np.argmax(e))
            if e[i] > r["max_err"]:
                r["max_err"], r["argmax"] = float(e[i]), float(x[i])
            r["max_y"] = max(r["max_y"], float(y.max()))
            r["points"] += x.size
        # below 2^-12: the host keeps relative accuracy, the target's argument
        # conversion absolute accuracy (2^-27)
        rng = np.random.default_rng(20240607)
        tiny = np.concatenate([2.0 ** np.arange(-126, -11),
                               np.exp(rng.uniform(np.log(2.0 ** -126), np.log(2.0 ** -12), 200_000))]).astype(F32)
        yt = approx.tanh(tiny, build).astype(np.float64)
        rt = np.tanh(tiny.astype(np.float64))
        r["tiny_rel_err"] = float(np.max(np.abs(yt - rt) / rt))
        r["tiny_abs_err"] = float(np.max(np.abs(yt - rt)))
        # |x| >= C: the result is y(C); tanh runs from tanh(C) to 1
        beyond = np.array([approx.clamp, np.nextafter(approx.clamp, F32(np.inf)), 87.5, 1e30,
                           np.finfo(F32).max, np.inf], F32)
        yb = approx.tanh(beyond, build)
        r["y_clamp"] = float(yb[0])
        r["tail_same"] = bool(np.all(yb == yb[0]) and np.all(approx.tanh(-beyond, build) == -yb[0]))
        r["tail_err"] = max(abs(float(yb[0]) - np.tanh(float(approx.clamp))), 1.0 - float(yb[0]))
        # the grids of tests/test_activation.cpp
        xg = test_grid(-10.0, 10.0, 2_000_001)
        yg = approx.tanh(xg, build)
        yg64 = yg.astype(np.float64)
        r["grid_err"] = float(np.max(np.abs(yg64 - np.tanh(xg.astype(np.float64)))))
        r["grid_drop_ulp"] = float(max(0.0, -np.min(np.diff(yg64)))) / 2.0 ** -23
        r["grid_odd"] = bool(np.all(approx.tanh(-xg, build) == -yg))
        r["grid_in_range"] = bool(np.all(np.abs(yg64) <= 1.0))
        xm = (-1.0 + 2.0 * np.arange(200_001) / 200_000.0).astype(F32)
        r["descents_on_unit"] = int(np.count_nonzero(np.diff(approx.tanh(xm, build).astype(np.float64)) < 0.0))
        xo = (10.0 + 10.0 * np.arange(100_001) / 100_000.0).astype(F32)
        r["not_one_beyond_10"] = int(np.count_nonzero(approx.tanh(xo, build) != F32(1.0)) +
                                     np.count_nonzero(approx.tanh(-xo, build) != F32(-1.0)))
        xl = test_grid(-20.0, 20.0, 2_000_001)
        yl = approx.logistic(xl, build).astype(np.float64)
        r["logistic_err"] = float(np.max(np.abs(yl - 1.0 / (1.0 + np.exp(-xl.astype(np.float64))))))
        r["logistic_drop_ulp"] = float(max(0.0, -np.min(np.diff(yl)))) / 2.0 ** -23
        nan = approx.tanh(np.array([np.nan], F32), build)[0]
        r["nan"] = "NaN" if np.isnan(nan) else repr(float(nan))
        out[build] = r
    return out


# --------------------------------------------------------------------------
# output
# --------------------------------------------------------------------------

def cxx_float(v):
    text = np.format_float_positional(F32(v), unique=True, trim="0")
    if F32(float(text)) != F32(v):
        raise RuntimeError(f"{text} does not round-trip to float32")
    return text + "f"


def cxx_block(approx):
    """The lines of activation.hpp's namespace tanh_fit, as they stand there."""
    lines = [BLOCK_BEGIN,
             "// generated by tools/python/fit_tanh.py",
             f"constexpr float fit_range = {cxx_float(approx.fit_range)};  // the fit's interval is [0, fit_range]",
             f"constexpr float clamp = {cxx_float(approx.clamp)};     // argument clamp (see fast_tanh)"]
    lines += [f"constexpr float p{k} = {cxx_float(v)};" for k, v in enumerate(approx.p[:-1])]
    lines.append(f"// p{approx.p.size - 1} = 1 (P is monic)")
    lines += [f"constexpr float q{k} = {cxx_float(v)};" for k, v in enumerate(approx.q)]
    lines.append(BLOCK_END)
    return lines


def header_block(path):
    with open(path, encoding="utf-8") as f:
        text = f.read().splitlines()
    try:
        begin = text.index(BLOCK_BEGIN)
        end = text.index(BLOCK_END, begin)
    except ValueError:
        raise RuntimeError(f"{path}: no '{BLOCK_BEGIN}' ... '{BLOCK_END}' block") from None
    return text[begin:end + 1]


def search(c, max_total):
    print(f"float64 minimax error of x P(x^2)/Q(x^2) on [0, {c}] (a = deg P, b = deg Q in x^2)")
    print(" a  b  error      alternations")
    for total in range(2, max_total + 1):
        for a in range(1, total):
            b = total - a
            emax, _, _, alt = fit_rational(a, b, c, nodes=4000, iterations=150)
            print(f"{a:2d} {b:2d}  {emax:.3e}  {alt} (minimax: {a + b + 2})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--num-degree", type=int, default=4, help="degree of P in x^2 (default 4)")
    ap.add_argument("--den-degree", type=int, default=4, help="degree of Q in x^2 (default 4)")
    ap.add_argument("--fit-range", type=float, default=9.0, help="fit interval [0, R] (default 9)")
    ap.add_argument("--clamp", type=float, default=16.0, help="argument clamp C (default 16)")
    ap.add_argument("--budget", type=float, default=5e-7,
                    help="max abs error allowed (default 5e-7, as tests/test_activation.cpp)")
    ap.add_argument("--search", action="store_true", help="list the float64 fit error per degree pair")
    ap.add_argument("--quick", action="store_true", help="verify on a dense grid instead of every float")
    ap.add_argument("--check", metavar="HEADER", help="fail unless HEADER's tanh_fit block is the one printed")
    ap.add_argument("--fit-only", action="store_true", help="skip the float32 verification")
    args = ap.parse_args()

    R, C = args.fit_range, args.clamp
    if args.search:
        search(R, 10)
        return 0
    if not 0.0 < R <= C:
        raise RuntimeError(f"need 0 < fit range ({R}) <= clamp ({C})")

    a, b = args.num_degree, args.den_degree
    emax, p, q, alt = fit_rational(a, b, R)
    print(f"fit: degrees ({a}, {b}) in x^2 on [0, {R:g}], 1 - tanh({R:g}) = {1.0 - np.tanh(R):.3e}")
    print(f"fit: float64 max abs error {emax:.3e}, {alt} alternations (minimax: {a + b + 2})")
    q = q / p[-1]
    p = p / p[-1]
    approx = Approximation(p.astype(F32), q.astype(F32), R, C)

    # The float32 coefficients in float64: no pole on [0, C], and how far the
    # quotient rises above 1 beyond the fit range (the result clamp removes it).
    xs = np.linspace(0.0, C, 160_001)
    ts = xs * xs
    qq = np.polynomial.polynomial.polyval(ts, approx.q.astype(np.float64))
    if not np.all(qq > 0.0):
        raise RuntimeError("Q has a zero on [0, clamp]")
    def excess(x):
        t = x * x
        return x * np.polynomial.polynomial.polyval(t, approx.p.astype(np.float64)) \
            / np.polynomial.polynomial.polyval(t, approx.q.astype(np.float64)) - 1.0
    print(f"float32 coefficients: Q > 0 on [0, {C:g}] (min {qq.min():.3e}); the quotient exceeds 1 "
          f"by {excess(R):.2e} at {R:g}, {excess(10.0):.2e} at 10, {excess(C):.2e} at {C:g}")

    res = {} if args.fit_only else verify(approx, args.quick)
    scope = "a 4000001-point grid" if args.quick else "every float32"
    worst = 0.0
    failures = []
    for build, r in res.items():
        how = ("a * b + c rounded twice, exact clamps" if build == "host"
               else "7 a * b + c fused (VFMA), VCVT fixed-point clamps")
        print(f"{build} ({how}):")
        print(f"  {scope} in [2^-12, {C:g}] ({r['points']} points): max abs error {r['max_err']:.3e} "
              f"at x = {r['argmax']:.7g}; max y {r['max_y']:.9f}")
        print(f"  |x| < 2^-12: max abs error {r['tiny_abs_err']:.2e}, max rel error {r['tiny_rel_err']:.2e}")
        print(f"  |x| >= {C:g}: y = {r['y_clamp']:.9f} (the same beyond: {r['tail_same']}), "
              f"max abs error {r['tail_err']:.3e}; tanh(NaN) = {r['nan']}")
        print(f"  test grid (2000001 points on [-10, 10]): max abs error {r['grid_err']:.3e}, largest drop "
              f"{r['grid_drop_ulp']:.2g} ulp of 1, odd {r['grid_odd']}, |y| <= 1 {r['grid_in_range']}")
        print(f"  descents on [-1, 1] (200001 points): {r['descents_on_unit']}; "
              f"not +-1 on +-[10, 20] (100001 points): {r['not_one_beyond_10']}")
        print(f"  logistic test grid (2000001 points on [-20, 20]): max abs error {r['logistic_err']:.3e}, "
              f"largest drop {r['logistic_drop_ulp']:.2g} ulp of 1")
        worst = max(worst, r["max_err"], r["tail_err"], r["tiny_abs_err"], r["grid_err"], r["logistic_err"])
        if r["max_y"] > 1.0 or not r["grid_in_range"] or not r["grid_odd"] or not r["tail_same"]:
            failures.append(f"{build}: |y| <= 1, oddness or the tail violated")
        if r["descents_on_unit"] or r["not_one_beyond_10"]:
            failures.append(f"{build}: not monotone on [-1, 1] or not exactly 1 beyond 10")
        if r["grid_drop_ulp"] > 8.0 or r["logistic_drop_ulp"] > 8.0:
            failures.append(f"{build}: a drop of more than 8 ulp of 1 between neighbouring grid points")
    if res:
        print(f"max abs error over all checks: {worst:.3e} (budget {args.budget:.1e})")
    if worst > args.budget:
        failures.append(f"max abs error {worst:.3e} exceeds the budget {args.budget:.1e}")
    print()
    block = cxx_block(approx)
    print("\n".join(block))
    if args.check:
        shipped = header_block(args.check)
        if shipped != block:
            diff = [f"{args.check} has '{s}', the fit gives '{g}'" for s, g in zip(shipped, block) if s != g]
            if len(shipped) != len(block):
                diff.append(f"{args.check}'s block has {len(shipped)} lines, the fit's {len(block)}")
            failures.append("; ".join(diff))
        else:
            print(f"check: {args.check} carries exactly this block")
    if failures:
        raise RuntimeError("; ".join(failures))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Exception as exc:  # one line on stderr, non-zero exit
        print(f"fit_tanh: error: {exc}", file=sys.stderr)
        sys.exit(1)
