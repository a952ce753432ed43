#!/usr/bin/python3
"""CTest test_seed_stats: tools/seed_stats.py, the intervals and tests behind every verdict of
docs/paper-seeds.md and tools/island_guard.py, against hand-computed values (statistics-table
quantiles, exact hypergeometric sums) and by coverage: 95 % intervals from 4 000 draws of
normal samples must cover the true value 95 % of the time, within 3 standard errors of a
proportion (±0.010).

usage: test_seed_stats.py TOOLS_DIR"""
import math
import sys

import numpy as np

sys.dont_write_bytecode = True
sys.path.insert(0, sys.argv[1])
import seed_stats as ss  # noqa: E402

failures = []


def check(cond, what):
    print(("ok:   " if cond else "FAIL: ") + what)
    if not cond:
        failures.append(what)


def close(a, b, tol, what):
    check(abs(a - b) <= tol, f"{what}: {a:.6g} against {b:.6g} (±{tol:g})")


# quantiles: the table itself, and between its rows (Welch's fractional df) against the value
# of the Student-t quantile function at df = 5.158 (2.5471) within the stated 0.5 %
for df, t in [(1, 12.706), (2, 4.303), (4, 2.776), (8, 2.306), (30, 2.042), (120, 1.980)]:
    close(ss.t975(df), t, 1e-9, f"t975({df})")
close(ss.t975(5.158), 2.5471, 0.005 * 2.5471, "t975(5.158) between the rows")
close(ss.t975(1e9), 1.960, 1e-3, "t975 tends to the normal quantile")
try:
    ss.t975(0.5)
    check(False, "t975 refuses df < 1")
except ValueError:
    check(True, "t975 refuses df < 1")

# mean and intervals, by hand
m, h, n = ss.mean_ci([1, 2, 3, 4, 5])
close(m, 3.0, 1e-12, "mean of 1..5")
close(h, 2.776 * math.sqrt(2.5) / math.sqrt(5), 1e-9, "half-width of 1..5 (t_4 s/√n)")
d, lo, hi = ss.diff_ci([1, 2, 3, 4, 5], [3, 4, 5, 6, 7])
close(d, 2.0, 1e-12, "difference of the means")
close(hi - d, 2.306, 1e-9, "Welch half-width with equal variances (df 8, se 1)")
d, lo, hi = ss.diff_ci([1, 2, 3], [2, 4, 6, 8, 10])  # va = 1/3, vb = 2: df = 5.158
close(hi - d, 2.5471 * math.sqrt(1 / 3 + 2), 0.005 * 2.5471 * math.sqrt(7 / 3),
      "Welch half-width with unequal variances (Welch–Satterthwaite df 5.158)")
close(ss.welch_t([10] * 5, [12] * 5, floor=1.0)[2], 2 / math.sqrt(0.4), 1e-12,
      "Welch t with the sd floored at one count")
check(math.isnan(ss.mean_ci([4.0])[1]), "no interval from one seed")

# proportions and Fisher's exact test, by hand
p, lo, hi = ss.wilson(5, 5)
close(lo, 0.5655, 1e-4, "Wilson lower bound of 5 in 5")
check(hi == 1.0 and ss.wilson(0, 5)[1] == 0.0, "Wilson bounds stay in [0, 1]")
close(ss.wilson(2, 5)[1], 0.1176, 1e-4, "Wilson lower bound of 2 in 5")
close(ss.fisher_greater(3, 3, 0, 9), 1 / 220, 1e-15, "Fisher: 3 of 3 against 0 of 9 is 1/C(12,3)")
close(ss.fisher_greater(5, 5, 0, 15), 1 / 15504, 1e-15, "Fisher: 5 of 5 against 0 of 15")
close(ss.fisher_greater(1, 5, 1, 5), 1 - 1 * math.comb(8, 5) / math.comb(10, 5), 1e-15,
      "Fisher: 1 of 5 against 1 of 5 is P(X ≥ 1)")

# verdicts
check(ss.increase_verdict(0.1, 1.0, 0.5) == ss.HOLDS, "interval above 0: holds")
check(ss.increase_verdict(-0.1, 0.3, 0.5) == ss.FAILS, "interval below the margin: does not hold")
check(ss.increase_verdict(-0.1, 0.8, 0.5) == ss.UNCLEAR, "interval across the margin: cannot tell")
check(ss.increase_verdict(0.1, 0.3, 0.5) == ss.FAILS,
      "a real increase below the margin: does not hold (too small to count)")
check(ss.increase_verdict(1e-18, 2e-18, 0.02) == ss.FAILS, "a flat count is not rising")
check(ss.pm(0.0, 1e-18) == "0 ± 1e-18" and ss.pm(5.0, 1e-15) == "5 ± 0",
      f"round-off intervals: {ss.pm(0.0, 1e-18)}, {ss.pm(5.0, 1e-15)}")
check(ss.increase_verdict(math.nan, math.nan, 0.5) == ss.UNCLEAR, "no interval: cannot tell")
check(ss.combine([ss.HOLDS, ss.HOLDS]) == ss.HOLDS and ss.combine([ss.HOLDS, ss.FAILS]) == ss.FAILS
      and ss.combine([ss.HOLDS, ss.UNCLEAR]) == ss.UNCLEAR, "a finding from its contrasts")
check(ss.pm(69.2, 0.894) == "69.20 ± 0.89" and ss.pm(1445.3, 19) == "1445 ± 19"
      and ss.pm(math.nan, 1) == "—", f"table cells: {ss.pm(69.2, 0.894)}, {ss.pm(1445.3, 19)}")

# coverage: the intervals are 95 % intervals
rng = np.random.default_rng(1)
trials = 4000
cov = sum(abs(ss.mean_ci(x)[0] - 3.0) <= ss.mean_ci(x)[1]
          for x in rng.normal(3.0, 2.0, (trials, 5)))
close(cov / trials, 0.95, 0.010, "coverage of mean_ci, 5 seeds")
cov = 0
for _ in range(trials):
    a, b = rng.normal(0.0, 1.0, 5), rng.normal(1.0, 3.0, 5)
    d, lo, hi = ss.diff_ci(a, b)
    cov += lo <= 1.0 <= hi
close(cov / trials, 0.95, 0.010, "coverage of diff_ci, 5 + 5 seeds, variances 1 and 9")

print(f"test_seed_stats: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
