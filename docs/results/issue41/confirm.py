#!/usr/bin/env python3
"""The confirmatory analysis of issue 41, exactly as docs/results/issue41/PROTOCOL.md fixes it
before its sweep ran.

    python3 docs/results/issue41/confirm.py DEFAULTS/aggregate.csv CANDIDATE/aggregate.csv

Needs SciPy (pip install scipy). Each aggregate holds one arm (the defaults; the candidate
setting), both GPMs (the aggregate's `mode`). Prints the primary endpoint, the secondary ones
with Holm's correction, and the issue's three figures with their intervals.
"""
import csv, statistics, sys
from scipy import stats

PAPER_GATE = 0.79  # the paper's whole-run gate passings per 100 cycles (flexible GPM)
TARGET_KEPT = 0.45  # the share of runs keeping sensor-guided gate passing


def rows(path):
    return list(csv.DictReader(open(path)))


def yes(r, key):
    return r[key] == "true"


def share_ci(k, n):
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="exact")
    return k / n, ci.low, ci.high


def fisher(a, b, key):
    """Fisher's exact test of `key` between run sets a and b; odds ratio and its exact CI."""
    ka, kb = sum(yes(r, key) for r in a), sum(yes(r, key) for r in b)
    table = [[ka, len(a) - ka], [kb, len(b) - kb]]
    res = stats.fisher_exact(table)
    ci = stats.contingency.odds_ratio(table).confidence_interval(0.95)
    return res.pvalue, res.statistic, (ci.low, ci.high), ka / len(a), kb / len(b)


def mann_whitney(a, b, key):
    x, y = [float(r[key]) for r in a], [float(r[key]) for r in b]
    res = stats.mannwhitneyu(x, y, alternative="two-sided")
    a12 = res.statistic / (len(x) * len(y))  # Vargha-Delaney A12: P(a > b) + P(a = b) / 2
    return res.pvalue, a12, statistics.median(x), statistics.median(y)


def median_ci(v):
    """Exact distribution-free 95 % interval of the median (order statistics)."""
    v = sorted(v)
    n = len(v)
    lo = int(stats.binom.ppf(0.025, n, 0.5))
    hi = n - 1 - lo
    return statistics.median(v), v[max(lo - 1, 0)], v[min(hi + 1, n - 1)]


def mean_ci(v):
    m = statistics.mean(v)
    half = stats.t.ppf(0.975, len(v) - 1) * statistics.stdev(v) / len(v) ** 0.5
    return m, m - half, m + half


def holm(ps):
    order = sorted(range(len(ps)), key=lambda i: ps[i])
    adj, running = [0.0] * len(ps), 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(ps) - rank) * ps[i]))
        adj[i] = running
    return adj


def main():
    defaults, candidate = rows(sys.argv[1]), rows(sys.argv[2])
    by = lambda rs, mode: [r for r in rs if r["mode"] == mode]
    print(f"defaults: {len(defaults)} runs; candidate: {len(candidate)} runs\n")

    print("## Primary: retention (kept), candidate against the defaults, both GPMs pooled\n")
    p, odds, ci, sc, sd = fisher(candidate, defaults, "kept")
    kc = sum(yes(r, "kept") for r in candidate)
    kd = sum(yes(r, "kept") for r in defaults)
    c, clo, chi = share_ci(kc, len(candidate))
    d, dlo, dhi = share_ci(kd, len(defaults))
    print(f"candidate {kc}/{len(candidate)} = {c:.1%} [{clo:.1%}, {chi:.1%}]; defaults {kd}/{len(defaults)} = {d:.1%} [{dlo:.1%}, {dhi:.1%}]")
    print(f"Fisher's exact test p = {p:.2g}, odds ratio {odds:.2f} [{ci[0]:.2f}, {ci[1]:.2f}]")
    print(f"the issue's target (>= {TARGET_KEPT:.0%} keep): {'met' if c >= TARGET_KEPT else 'not met'} by the point estimate; "
          f"{'the whole interval is above it' if clo >= TARGET_KEPT else 'the interval reaches below it' if chi >= TARGET_KEPT else 'the whole interval is below it'}\n")

    print("## Secondary endpoints (Holm's correction over the five)\n")
    tests = []
    p1, a1, m1c, m1d = mann_whitney(candidate, defaults, "gate_passings_per_100_cycles")
    tests.append(("S1 whole-run gate passings per 100 cycles, candidate v defaults (Mann-Whitney)", p1, f"A12 = {a1:.2f}; medians {m1c:.3f} v {m1d:.3f}"))
    p2, a2, m2c, m2d = mann_whitney(candidate, defaults, "collisions_per_robot_per_1000")
    tests.append(("S2 collisions per robot per 1,000 cycles, candidate v defaults (Mann-Whitney)", p2, f"A12 = {a2:.2f}; medians {m2c:.2f} v {m2d:.2f}"))
    p3, o3, c3, s3c, s3d = fisher(candidate, defaults, "sensor_guided_gate_passing")
    tests.append(("S3 sensor-guided gate passing at some time, candidate v defaults (Fisher)", p3, f"{s3c:.1%} v {s3d:.1%}, odds ratio {o3:.2f} [{c3[0]:.2f}, {c3[1]:.2f}]"))
    p4, o4, c4, s4f, s4x = fisher(by(candidate, "flexible"), by(candidate, "fixed"), "kept")
    tests.append(("S4 retention, flexible v fixed GPM, candidate (Fisher)", p4, f"{s4f:.1%} v {s4x:.1%}, odds ratio {o4:.2f} [{c4[0]:.2f}, {c4[1]:.2f}]"))
    p5, o5, c5, s5f, s5x = fisher(by(defaults, "flexible"), by(defaults, "fixed"), "kept")
    tests.append(("S5 retention, flexible v fixed GPM, defaults (Fisher)", p5, f"{s5f:.1%} v {s5x:.1%}, odds ratio {o5:.2f} [{c5[0]:.2f}, {c5[1]:.2f}]"))
    adj = holm([t[1] for t in tests])
    print("| endpoint | p | Holm-adjusted p | effect |")
    print("|---|---|---|---|")
    for (name, p, eff), q in zip(tests, adj):
        print(f"| {name} | {p:.2g} | {q:.2g}{' (significant at 0.05)' if q < 0.05 else ''} | {eff} |")

    print("\n## The issue's figures, per arm and GPM, with 95 % intervals\n")
    print("| arm | GPM | runs | kept (exact CI) | mean whole-run gate passings / 100 cycles (t CI) | median collisions / robot / 1,000 (exact CI) |")
    print("|---|---|---|---|---|---|")
    for arm, rs in (("defaults", defaults), ("candidate", candidate)):
        for mode in ("fixed", "flexible", None):
            sel = rs if mode is None else by(rs, mode)
            k = sum(yes(r, "kept") for r in sel)
            s, lo, hi = share_ci(k, len(sel))
            g, glo, ghi = mean_ci([float(r["gate_passings_per_100_cycles"]) for r in sel])
            m, mlo, mhi = median_ci([float(r["collisions_per_robot_per_1000"]) for r in sel])
            print(f"| {arm} | {mode or 'both'} | {len(sel)} | {s:.1%} [{lo:.1%}, {hi:.1%}] | {g:.3f} [{glo:.3f}, {ghi:.3f}] | {m:.2f} [{mlo:.2f}, {mhi:.2f}] |")


if __name__ == "__main__":
    main()
