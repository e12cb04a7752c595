#!/usr/bin/env python3
"""Check the bounds of the Armv6-M fast divide's reciprocal steps.

hal/cortex-m/src/armv6m_float.S computes the 25 quotient bits
Q = floor(A 2^24 / B) of two significands, B in [2^23, 2^24) and A in
[B, 2B), from a reciprocal, with MULS (32 x 32 -> the low 32 bits):

  y0 = T[(B >> 16) - 128],  T[i] = floor(2^22 / (i + 128.5))   (~2^38 / B)
  e  = -(B y0) mod 2^32 as a signed word                        (2^38 - B y0)
  y1 = 2^9 y0 + (y0 (e >> 14) >> 15)                            (~2^47 / B)
  q1 = ((A >> 9) (y1 >> 8)) >> 18                               (Q's top 13 bits)
  r1 = 2^12 A - q1 B mod 2^32                                   (exact if in range)
  q2 = ((r1 >> 8) (y1 >> 9)) >> 18                              (the low 12)
  q  = 2^12 q1 + q2,  r = 2^24 A - q B mod 2^32, then q + 1 if r >= B.

Each step is right only while its word holds the true value: e and the
products y0 (e >> 14) as signed words, the two digit products and r1 and r
as unsigned ones. Two checks, both over every B (all 2^23):

  - for every dividend, by bounds: e and y0 (e >> 14) depend on B alone;
    y1 <= 2^47 / B, so no digit overshoots and r1, r >= 0; the first digit
    product is largest at A = 2B - 1; and with A = 2^9 h + l (l < 2^9) the
    floor in q1 gives 2^18 r1 < 2^30 l + h (2^39 - (y1 >> 8) B) + 2^18 B,
    and the same for r from r1, which bounds r1, the second digit product
    and r (r < 2B) for every A in [B, 2B);
  - the steps themselves in exact integers, with dividends at the ends of
    their range and random ones: q is Q or Q - 1 with r in [0, 2B), so the
    one correction gives Q and the exact remainder (the sticky bit).

Usage: tools/python/fdiv_reciprocal.py [--random N]   (exit 1 on a violation)
"""
import argparse
import sys

import numpy as np

WORD = 1 << 32


def table():
    return np.array([(1 << 23) // (257 + 2 * i) for i in range(128)], dtype=np.int64)


def steps(a, b, t):
    """The quantities of each step, exact (int64 holds every one)."""
    y0 = t[(b >> 16) - 128]
    e = (1 << 38) - b * y0  # the true value the signed word must hold
    t1 = y0 * (e >> 14)  # numpy >> on int64 is arithmetic, as ASRS
    y1 = (y0 << 9) + (t1 >> 15)
    p1 = (a >> 9) * (y1 >> 8)
    q1 = p1 >> 18
    r1 = (a << 12) - q1 * b
    p2 = (r1 >> 8) * (y1 >> 9)
    q = (q1 << 12) + (p2 >> 18)
    r = (a << 24) - q * b
    return {"e": e, "t1": t1, "p1": p1, "r1": r1, "p2": p2, "r": r, "q": q}


def every_dividend(b, t):
    """The words' bounds for every A in [B, 2B), per B; the failures."""
    y0 = t[(b >> 16) - 128]
    e = (1 << 38) - b * y0
    t1 = y0 * (e >> 14)
    y1 = (y0 << 9) + (t1 >> 15)
    c, d = y1 >> 8, y1 >> 9
    failures = []
    if np.abs(e).max() >= 1 << 31 or np.abs(t1).max() >= 1 << 31:
        failures.append("e or y0 (e >> 14) beyond a signed word")
    if not ((c * b <= 1 << 39).all() and (d * b <= 1 << 38).all()):
        failures.append("y1 above 2^47 / B: a digit can overshoot")
    h = (2 * b - 1) >> 9
    if not (h * c < WORD).all():
        failures.append("the first digit product beyond a word")
    r1 = ((511 << 30) + h * ((1 << 39) - c * b) + (b << 18) - 1) >> 18  # r1 <= this
    p2 = (r1 >> 8) * d
    if not (p2 < WORD).all():
        failures.append("the second digit product beyond a word")
    r = ((255 << 30) + (r1 >> 8) * ((1 << 38) - d * b) + (b << 18)) >> 18  # r < this + 1
    if not (r < 2 * b).all():
        failures.append("the remainder can reach 2B")
    print(f"fdiv_reciprocal: for every dividend: r1 < {int(r1.max()) + 1}, second digit product < "
          f"{int(p2.max()) + 1}, r / 2B < {float((r / (2 * b)).max()):.3f}")
    return failures


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--random", type=int, default=4, help="passes of random dividends over every B")
    args = ap.parse_args()
    t = table()
    b = np.arange(1 << 23, 1 << 24, dtype=np.int64)
    rng = np.random.default_rng(20261225)
    dividends = [b, b + 1, 2 * b - 1, 2 * b - 2]
    for _ in range(args.random):
        dividends.append(b + (rng.random(b.size) * b).astype(np.int64))
    signed_max, unsigned_max = (1 << 31) - 1, WORD - 1
    worst = {k: 0 for k in ("e", "t1", "p1", "r1", "p2", "r")}
    bad = 0
    for a in dividends:
        a = np.minimum(a, 2 * b - 1)
        s = steps(a, b, t)
        for k in ("e", "t1"):
            worst[k] = max(worst[k], int(np.abs(s[k]).max()))
        for k in ("p1", "r1", "p2", "r"):
            bad += int((s[k] < 0).sum())
            worst[k] = max(worst[k], int(s[k].max()))
        quotient = (a << 24) // b
        bad += int(((s["q"] != quotient) & (s["q"] != quotient - 1)).sum())
        bad += int((s["r"] >= 2 * b).sum())
    cases = len(dividends) * b.size
    failures = every_dividend(b, t)
    for f in failures:
        print(f"fdiv_reciprocal: {f}")
    bad += len(failures)
    for k, limit in (("e", signed_max), ("t1", signed_max), ("p1", unsigned_max), ("r1", unsigned_max),
                     ("p2", unsigned_max), ("r", unsigned_max)):
        print(f"fdiv_reciprocal: largest |{k}| {worst[k]} (word limit {limit})")
        bad += worst[k] > limit
    print(f"fdiv_reciprocal: {cases} dividend and divisor pairs, every divisor significand; "
          f"q is Q or Q - 1 and the remainder in [0, 2B): {'yes' if bad == 0 else 'NO'}")
    return 0 if bad == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
