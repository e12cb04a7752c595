#!/usr/bin/env python3
"""Fit and verify the firmware's float32 tanh (firmware/include/adp/activation.hpp).

The approximation is one odd rational function on a clamped argument,

    tanh(x) ~= x P(t) / Q(t),   t = x^2,   |x| <= c,   P monic of degree a, Q of degree b,

evaluated in two algebraically identical ways and selected without a branch:

    |x| <  s:  y = (x P(t)) / Q(t)                 P, Q by Horner in t
    |x| >= s:  y = 1 - A(x) / Q(t),  A = Q - x P    A in factored form

Near 1 the plain quotient carries the relative rounding error of P and Q into
the result (a few ulp of 1.0, and it jitters up and down between neighbouring
arguments). A = Q(x^2) - x P(x^2) is the numerator of 1 - tanh; for x >= 0 it
is positive and tiny against Q, so it cannot be evaluated by Horner
(cancellation), but its roots lie in the right half plane and the factored form

    A(x) = (rho - x) * prod_i ((x - alpha_i)^2 + beta_i^2)

sums only positive terms: A / Q then has a small relative error, 1 - A / Q a
small absolute error, and y is monotone on any grid much coarser than that
error. The fit itself is done in float64:

1. Linearised least squares (Sanathanan-Koerner: divide by the previous Q) with
   Lawson's multiplicative weights, iterated towards the minimax fit of the
   absolute error on [0, c]; the best iterate is kept.
2. P is scaled to be monic and P, Q are rounded to float32. The roots of A are
   taken from the float64 fit (Newton-polished): its error stays below
   1 - tanh(c), so A > 0 on [0, c], which the float32 rounding of P and Q
   alone need not preserve right at the clamp. The two branches then differ
   by the coefficient rounding only (printed as the gap).
3. The split s is chosen on a dense grid to minimise the float32 error.

Degrees: (4, 4) is the smallest pair with a >= b (the factored form needs
deg A = 2a + 1 odd with one real root) whose fit error sits well below the
float32 rounding; see --search: (4, 3) and (3, 4) fit only to 5.0e-7 and
3.4e-7. The clamp c = 9 leaves 1 - tanh(c) = 3.0e-8.

Verification emulates the C++ evaluation order in numpy.float32 arithmetic,
both with every `a * b + c` rounded twice (plain, e.g. x86-64 host) and fused
into one rounding (as GCC contracts them to VFMA on a Cortex-M4F), on every
float32 in [2^-12, c] (below that the result is x to within rounding, checked on
samples), plus the tail |x| > c, the test grid of tests/test_activation.cpp
(error, oddness, monotonicity) and the logistic 0.5 + 0.5 tanh(x / 2).

Usage:  python3 tools/python/fit_tanh.py            fit (4, 4), verify, print C++ lines
        python3 tools/python/fit_tanh.py --search   float64 fit error per degree pair
        python3 tools/python/fit_tanh.py --quick    verify on a 4M-point grid only
"""

import argparse
import sys

import numpy as np

F32 = np.float32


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
            best = (emax, ps.copy(), qs.copy(), err.copy(), x)
        q_prev = qv
        weight = weight * np.abs(err)
        weight = np.maximum(weight / weight.sum(), 1e-15)
    emax, ps, qs, err, xs = best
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


def factor_numerator_of_one_minus(p, q, c):
    """Roots of A(x) = Q(x^2) - x P(x^2) (P monic, deg 2a+1 > 2b): (rho, alpha[], beta2[])."""
    a, b = p.size - 1, q.size - 1
    if 2 * a + 1 <= 2 * b:
        raise RuntimeError(f"degrees ({a}, {b}): the factored form needs deg P >= deg Q")
    coef = np.zeros(2 * a + 2)
    coef[0:2 * b + 1:2] += q
    coef[1:2 * a + 2:2] -= p
    roots = np.roots(coef[::-1]).astype(complex)
    poly = np.polynomial.Polynomial(coef)
    dpoly = poly.deriv()
    for _ in range(8):
        roots = roots - poly(roots) / dpoly(roots)
    real = roots[np.abs(roots.imag) <= 1e-9 * np.abs(roots)].real
    upper = roots[roots.imag > 1e-9 * np.abs(roots)]
    if real.size != 1 or upper.size != a:
        raise RuntimeError(f"A = Q - xP has {real.size} real roots; the factored form needs exactly one")
    rho = real[0]
    if not rho > c:
        raise RuntimeError(f"A = Q - xP has a real root {rho:.6g} inside [0, c = {c}]: 1 - y changes sign")
    order = np.argsort(upper.real)
    return rho, upper.real[order], upper.imag[order] ** 2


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


class Approximation:
    """The float32 constants and the emulated evaluation of adp::fast_tanh."""

    def __init__(self, p, q, rho, alpha, beta2, clamp, split):
        self.p = np.asarray(p, F32)
        self.q = np.asarray(q, F32)
        self.rho = F32(rho)
        self.alpha = np.asarray(alpha, F32)
        self.beta2 = np.asarray(beta2, F32)
        self.clamp = F32(clamp)
        self.split = F32(split)
        if self.p[-1] != F32(1.0):
            raise RuntimeError("P must be monic")

    def branches(self, x, fused):
        """(ax, direct, complement) for float32 x: y = direct below the split, else complement."""
        def madd(u, v, w):
            return fma32(u, v, w) if fused else (u * v + w).astype(F32)
        ax = np.minimum(np.abs(np.asarray(x, F32)), self.clamp)  # integer min on the bits in C++
        t = ax * ax
        pv = t + self.p[-2]  # monic: innermost step is an add
        for ck in self.p[-3::-1]:
            pv = madd(t, pv, ck)
        qv = madd(t, np.full_like(t, self.q[-1]), self.q[-2])
        for ck in self.q[-3::-1]:
            qv = madd(t, qv, ck)
        odd = ax * pv
        av = self.rho - ax
        for al, b2 in zip(self.alpha, self.beta2):
            d = ax - al
            av = av * madd(d, d, b2)
        direct = odd / qv
        complement = F32(1.0) - av / qv
        return ax, direct, complement

    def tanh(self, x, fused):
        x = np.asarray(x, F32)
        ax, direct, complement = self.branches(x, fused)
        y = np.where(ax < self.split, direct, complement)
        y = np.copysign(y, x)
        return np.where(np.isnan(x), np.float32(np.nan), y).astype(F32)

    def logistic(self, x, fused):
        x = np.asarray(x, F32)
        h = self.tanh(F32(0.5) * x, fused)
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


def choose_split(approx, lo=0.25, hi=3.0, n=400_001):
    """Split minimising max(direct error below, complement error above) over both roundings."""
    x = np.linspace(lo, hi, n).astype(F32)
    ref = np.tanh(x.astype(np.float64))
    ed = np.zeros(n)
    ec = np.zeros(n)
    for fused in (False, True):
        _, d, cpl = approx.branches(x, fused)
        ed = np.maximum(ed, np.abs(d - ref))
        ec = np.maximum(ec, np.abs(cpl - ref))
    left = np.maximum.accumulate(ed)
    right = np.maximum.accumulate(ec[::-1])[::-1]
    cost = np.maximum(np.concatenate([[0.0], left[:-1]]), right)
    return float(x[int(np.argmin(cost))])


def verify(approx, quick):
    """Measured errors; returns a dict of results per rounding mode."""
    out = {}
    for fused in (False, True):
        mode = "fused" if fused else "plain"
        r = {"max_err": 0.0, "argmax": 0.0, "max_y": -1.0, "min_y": 2.0, "points": 0}
        chunks = [np.linspace(2.0 ** -12, float(approx.clamp), 4_000_001).astype(F32)] if quick \
            else float_range(2.0 ** -12, approx.clamp)
        for x in chunks:
            y = approx.tanh(x, fused)
            e = np.abs(y.astype(np.float64) - np.tanh(x.astype(np.float64)))
            i = int(np.argmax(e))
            if e[i] > r["max_err"]:
                r["max_err"], r["argmax"] = float(e[i]), float(x[i])
            r["max_y"] = max(r["max_y"], float(y.max()))
            r["min_y"] = min(r["min_y"], float(y.min()))
            r["points"] += x.size
        # below 2^-12: relative error against tanh (the quotient keeps relative accuracy)
        rng = np.random.default_rng(20240607)
        tiny = np.concatenate([2.0 ** np.arange(-126, -11), np.exp(rng.uniform(np.log(2.0 ** -126), np.log(2.0 ** -12), 200_000))]).astype(F32)
        yt = approx.tanh(tiny, fused).astype(np.float64)
        rt = np.tanh(tiny.astype(np.float64))
        r["tiny_rel_err"] = float(np.max(np.abs(yt - rt) / rt))
        r["tiny_abs_err"] = float(np.max(np.abs(yt - rt)))
        # tail: for |x| >= c the result is y(c); tanh runs from tanh(c) to 1
        yc = float(approx.tanh(np.array([approx.clamp]), fused)[0])
        r["y_clamp"] = yc
        r["tail_err"] = max(abs(yc - np.tanh(float(approx.clamp))), 1.0 - yc)
        # the test grid
        xg = test_grid(-10.0, 10.0, 2_000_001)
        yg = approx.tanh(xg, fused)
        r["grid_err"] = float(np.max(np.abs(yg.astype(np.float64) - np.tanh(xg.astype(np.float64)))))
        r["grid_descents"] = int(np.count_nonzero(np.diff(yg.astype(np.float64)) < 0.0))
        r["grid_odd"] = bool(np.all(approx.tanh(-xg, fused) == -yg))
        xl = test_grid(-20.0, 20.0, 2_000_001)
        yl = approx.logistic(xl, fused).astype(np.float64)
        r["logistic_err"] = float(np.max(np.abs(yl - 1.0 / (1.0 + np.exp(-xl.astype(np.float64))))))
        r["logistic_descents"] = int(np.count_nonzero(np.diff(yl) < 0.0))
        out[mode] = r
    return out


# --------------------------------------------------------------------------
# output
# --------------------------------------------------------------------------

def cxx_float(v):
    text = np.format_float_positional(F32(v), unique=True, trim="0")
    if F32(float(text)) != F32(v):
        raise RuntimeError(f"{text} does not round-trip to float32")
    return text + "f"


def print_cxx(approx):
    print("  // generated by tools/python/fit_tanh.py")
    print(f"  constexpr float clamp = {cxx_float(approx.clamp)};")
    print(f"  constexpr float split = {cxx_float(approx.split)};")
    for k, v in enumerate(approx.p[:-1]):
        print(f"  constexpr float p{k} = {cxx_float(v)};")
    print(f"  // p{approx.p.size - 1} = 1 (P is monic)")
    for k, v in enumerate(approx.q):
        print(f"  constexpr float q{k} = {cxx_float(v)};")
    print(f"  constexpr float rho = {cxx_float(approx.rho)};")
    for k, (al, b2) in enumerate(zip(approx.alpha, approx.beta2), start=1):
        print(f"  constexpr float alpha{k} = {cxx_float(al)};")
        print(f"  constexpr float beta2_{k} = {cxx_float(b2)};")


def search(c, max_total):
    print(f"float64 minimax error of x P(x^2)/Q(x^2) on [0, {c}] (a = deg P, b = deg Q in x^2)")
    print("the firmware's factored complement needs a >= b; it adds one multiply-add per root pair")
    print(" a  b  Horner steps (a + b)  error      alternations")
    for total in range(2, max_total + 1):
        for a in range(1, total):
            b = total - a
            emax, _, _, alt = fit_rational(a, b, c, nodes=4000, iterations=150)
            print(f"{a:2d} {b:2d}  {a + b:20d}  {emax:.3e}  {alt} (minimax: {a + b + 2})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--num-degree", type=int, default=4, help="degree of P in x^2 (default 4)")
    ap.add_argument("--den-degree", type=int, default=4, help="degree of Q in x^2 (default 4)")
    ap.add_argument("--clamp", type=float, default=9.0, help="argument clamp c (default 9)")
    ap.add_argument("--budget", type=float, default=5e-7, help="max abs error allowed (default 5e-7)")
    ap.add_argument("--target", type=float, default=3e-7, help="max abs error aimed at (default 3e-7)")
    ap.add_argument("--search", action="store_true", help="list the float64 fit error per degree pair")
    ap.add_argument("--quick", action="store_true", help="verify on a dense grid instead of every float")
    args = ap.parse_args()

    c = args.clamp
    if args.search:
        search(c, 10)
        return 0

    a, b = args.num_degree, args.den_degree
    emax, p, q, alt = fit_rational(a, b, c)
    print(f"fit: degrees ({a}, {b}) in x^2, clamp {c}, 1 - tanh(c) = {1.0 - np.tanh(c):.3e}")
    print(f"fit: float64 max abs error {emax:.3e}, {alt} alternations (minimax: {a + b + 2})")
    if not emax < 1.0 - np.tanh(c):
        raise RuntimeError(f"fit error {emax:.3e} is not below 1 - tanh(c): y would reach 1 inside [0, c]")
    q = q / p[-1]
    p = p / p[-1]
    p32 = p.astype(F32).astype(np.float64)
    q32 = q.astype(F32).astype(np.float64)
    # A from the float64 fit, whose error (below 1 - tanh(c)) keeps 1 - y > 0 on [0, c];
    # the float32 rounding of P and Q alone can move that root inside [0, c].
    rho, alpha, beta2 = factor_numerator_of_one_minus(p, q, c)

    # consistency of the factored A with Q - xP (extended precision reference)
    xs = np.linspace(0.0, c, 20001).astype(np.longdouble)
    ts = xs * xs
    a_direct = np.polynomial.polynomial.polyval(ts, q32.astype(np.longdouble)) \
        - xs * np.polynomial.polynomial.polyval(ts, p32.astype(np.longdouble))
    a_fact = (F32(rho).astype(np.longdouble) - xs)
    for al, b2 in zip(alpha.astype(F32), beta2.astype(F32)):
        a_fact = a_fact * ((xs - np.longdouble(al)) ** 2 + np.longdouble(b2))
    q_ext = np.polynomial.polynomial.polyval(ts, q32.astype(np.longdouble))
    gap = float(np.max(np.abs((a_fact - a_direct) / q_ext)))
    if not F32(rho) > F32(c):
        raise RuntimeError(f"the real root of A, {rho:.9g}, does not round above the clamp {c}")
    print(f"factors: rho = {rho:.6f} (> clamp {c}); gap between the branches' rationals "
          f"max |(A_factored - (Q - xP)) / Q| = {gap:.2e}")

    approx = Approximation(p32, q32, rho, alpha, beta2, c, 1.0)
    split = float(f"{choose_split(approx):.3g}")
    approx = Approximation(p32, q32, rho, alpha, beta2, c, split)
    print(f"split: |x| < {split}: x P / Q, else 1 - A / Q")

    res = verify(approx, args.quick)
    scope = "4M-point grid" if args.quick else "every float32"
    worst = 0.0
    for mode, r in res.items():
        print(f"float32 {mode:5s} (a*b+c rounded {'once' if mode == 'fused' else 'twice'}):")
        print(f"  {scope} in [2^-12, c] ({r['points']} points): max abs error {r['max_err']:.3e} at x = {r['argmax']:.7g}")
        print(f"  max y {r['max_y']:.9f}, min y {r['min_y']:.3e}")
        print(f"  |x| < 2^-12: max rel error {r['tiny_rel_err']:.2e}, max abs error {r['tiny_abs_err']:.2e}")
        print(f"  |x| >= c: y(c) = {r['y_clamp']:.9f}, max abs error {r['tail_err']:.3e}")
        print(f"  test grid (2000001 points on [-10, 10]): max abs error {r['grid_err']:.3e}, "
              f"descents {r['grid_descents']}, odd {r['grid_odd']}")
        print(f"  logistic test grid (2000001 points on [-20, 20]): max abs error {r['logistic_err']:.3e}, "
              f"descents {r['logistic_descents']}")
        worst = max(worst, r["max_err"], r["tail_err"], r["tiny_abs_err"], r["grid_err"], r["logistic_err"])
        if r["max_y"] > 1.0 or r["grid_descents"] or not r["grid_odd"] or r["logistic_descents"]:
            raise RuntimeError(f"{mode}: |y| <= 1, oddness or monotonicity violated")
    print(f"max abs error over all checks: {worst:.3e} (target {args.target:.1e}, budget {args.budget:.1e})")
    print()
    print_cxx(approx)
    if worst > args.budget:
        raise RuntimeError(f"max abs error {worst:.3e} exceeds the budget {args.budget:.1e}")
    if worst > args.target:
        print(f"warning: max abs error {worst:.3e} is above the target {args.target:.1e}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Exception as exc:  # one line on stderr, non-zero exit
        print(f"fit_tanh: error: {exc}", file=sys.stderr)
        sys.exit(1)
