#!/usr/bin/python3
"""Statistics over seeds, one place for the tools that compare runs of a random process
(tools/paper_report.py's seed ensembles, tools/island_guard.py's guard).

- mean_ci(x): the mean and the half-width of its two-sided 95 % Student-t interval;
- diff_ci(a, b): mean(b) − mean(a) and its 95 % Welch interval (Welch–Satterthwaite degrees of
  freedom), each sample's standard deviation optionally floored (counts: one count);
- welch_t(a, b, floor): |mean(b) − mean(a)| / its standard error, the guard's statistic;
- wilson(k, n): a proportion over seeds and its 95 % Wilson interval;
- fisher_greater(k1, n1, k2, n2): Fisher's exact one-sided p that k1/n1 exceeds k2/n2;
- SIZE_CLASSES: the paper's size classes of crossing aggregates (1, 2–6, 7–18, ≥ 19);
- increase_verdict(lo, hi, margin): "does not hold" when the interval of an increase lies
  below `margin` (an increase as large as the margin is excluded at 95 %), "holds" when it lies
  above 0 (and reaches the margin), "cannot tell" otherwise.

No SciPy: the t quantiles are tabulated (two-sided 95 %, from any statistics table) and
interpolated (log t linear in 1/df), exact at the tabulated df and within 0.5 % between them
(tests/unit/io/test_seed_stats.py).

    /usr/bin/python3 tools/seed_stats.py   # prints a self-check against the table
"""
import math

# two-sided 95 % quantiles t_{0.975, df}
# (the fractional rows are for Welch's degrees of freedom; the same quantile function gives them)
_T975 = [(1, 12.706), (1.25, 8.028), (1.5, 6.0167), (1.75, 4.9488), (2, 4.303), (2.5, 3.5747),
         (3, 3.182), (3.5, 2.9401), (4, 2.776), (4.5, 2.6589), (5, 2.571), (6, 2.447), (7, 2.365),
         (8, 2.306), (9, 2.262), (10, 2.228), (12, 2.179), (15, 2.131), (20, 2.086),
         (30, 2.042), (40, 2.021), (60, 2.000), (120, 1.980), (math.inf, 1.960)]

HOLDS, FAILS, UNCLEAR = "holds", "does not hold", "cannot tell"

# The paper's size classes of the aggregates crossing a plane (it reads its Figs. 6, 11 and 13
# in these): (smallest, largest, label). One definition for paper_report and island_guard.
SIZE_CLASSES = [(1, 1, "1"), (2, 6, "2–6"), (7, 18, "7–18"), (19, math.inf, "≥ 19")]


def t975(df):
    """Two-sided 95 % Student-t quantile for df ≥ 1 degrees of freedom (df may be fractional,
    as Welch's is)."""
    if not df >= 1:
        raise ValueError(f"t975: df = {df} (need ≥ 1: at least two seeds)")
    for (d0, t0), (d1, t1) in zip(_T975, _T975[1:]):
        if df <= d1:
            # log t linear in 1/df (towards the normal quantile at 1/df = 0)
            w = (1 - d0 / df) if d1 == math.inf else (1 / d0 - 1 / df) / (1 / d0 - 1 / d1)
            return math.exp(math.log(t0) + w * (math.log(t1) - math.log(t0)))
    return _T975[-1][1]


def _finite(x):
    return [float(v) for v in x if v is not None and math.isfinite(float(v))]


def mean_sd(x, floor=0.0):
    x = _finite(x)
    n = len(x)
    if n == 0:
        return math.nan, math.nan, 0
    m = sum(x) / n
    s = math.sqrt(sum((v - m) ** 2 for v in x) / (n - 1)) if n > 1 else math.nan
    return m, (max(floor, s) if n > 1 else s), n


def mean_ci(x, floor=0.0):
    """(mean, half-width of the 95 % interval, n); the half-width is NaN below two values."""
    m, s, n = mean_sd(x, floor)
    return m, (t975(n - 1) * s / math.sqrt(n) if n > 1 else math.nan), n


def diff_ci(a, b, floor=0.0):
    """(d, lo, hi) with d = mean(b) − mean(a) and its 95 % Welch interval [lo, hi]."""
    ma, sa, na = mean_sd(a, floor)
    mb, sb, nb = mean_sd(b, floor)
    d = mb - ma
    if na < 2 or nb < 2:
        return d, math.nan, math.nan
    va, vb = sa * sa / na, sb * sb / nb
    se = math.sqrt(va + vb)
    if se == 0:
        return d, d, d
    df = (va + vb) ** 2 / ((va * va / (na - 1) if va else 0) + (vb * vb / (nb - 1) if vb else 0))
    h = t975(max(1.0, df)) * se
    return d, d - h, d + h


def welch_t(a, b, floor=0.0):
    """(mean a, mean b, |t|) of Welch's two-sample statistic."""
    ma, sa, na = mean_sd(a, floor)
    mb, sb, nb = mean_sd(b, floor)
    se = math.sqrt(sa * sa / na + sb * sb / nb)
    return ma, mb, (abs(ma - mb) / se if se > 0 else (0.0 if ma == mb else math.inf))


def wilson(k, n):
    """(k/n, lo, hi): a proportion of k in n (seeds that clog, say) and its 95 % Wilson score
    interval, which stays inside [0, 1] and is not empty at k = 0 or k = n."""
    if n == 0:
        return math.nan, math.nan, math.nan
    z = 1.959964
    p = k / n
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return p, (0.0 if k == 0 else max(0.0, c - h)), (1.0 if k == n else min(1.0, c + h))


def fisher_greater(k1, n1, k2, n2):
    """One-sided p of Fisher's exact test that a proportion k1/n1 (seeds of one case that clog)
    exceeds k2/n2 (those of the others): the hypergeometric P(X ≥ k1) with the k1 + k2 events
    spread over n1 + n2 seeds at random."""
    K, N = k1 + k2, n1 + n2
    tot = math.comb(N, n1)
    return sum(math.comb(K, x) * math.comb(N - K, n1 - x)
               for x in range(k1, min(K, n1) + 1)) / tot


def increase_verdict(lo, hi, margin):
    """From the 95 % interval [lo, hi] of an increase: FAILS if hi < margin (an increase of
    `margin` or more is excluded: none, or one too small to count), HOLDS if lo > 0 (and the
    interval reaches the margin), UNCLEAR otherwise (or without an interval)."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return UNCLEAR
    if hi < margin:
        return FAILS
    if lo > 0:
        return HOLDS
    return UNCLEAR


def combine(verdicts):
    """A finding made of several contrasts: HOLDS if every one holds, FAILS if any fails,
    UNCLEAR otherwise."""
    v = list(verdicts)
    if v and all(x == HOLDS for x in v):
        return HOLDS
    if any(x == FAILS for x in v):
        return FAILS
    return UNCLEAR


def pm(m, h, spec=".3g"):
    """'m ± h' for a table cell, both to the decimal of the half-width's second significant
    digit (69.2 ± 0.9, 1445 ± 19); `spec` for m alone when there is no interval; '—' for NaN."""
    if m is None or not math.isfinite(m):
        return "—"
    if h is None or not math.isfinite(h):
        return format(m, spec)
    if h <= 1e-12 * max(abs(m), 1e-300):
        return format(m, spec) + " ± 0"
    dec = max(0, 1 - math.floor(math.log10(abs(h))))
    if dec > 6:  # a tiny interval (round-off of a flat quantity): the mean as it is, h in %g
        return f"{format(m, spec)} ± {h:.1g}"
    return f"{m:.{dec}f} ± {h:.{dec}f}"


if __name__ == "__main__":
    for df, t in _T975[:-1]:
        assert abs(t975(df) - t) < 1e-12, (df, t975(df), t)
    print("t975 reproduces its table; t975(8.5) =", round(t975(8.5), 4))
