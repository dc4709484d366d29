#!/usr/bin/env python3
"""Recomputes the figures of docs/RESULTS.md that `evoswarm compare` and tables.py do not print:
trend in eps_trans, collision medians, the seed-clustering analysis, the eps_trans end points, and
the t_fit test. Reads only the committed CSVs beside this file.

Usage: python3 docs/results/analysis.py   (needs scipy: pip install scipy)
"""
import csv
import os
import statistics as st

from scipy import stats

HERE = os.path.dirname(os.path.abspath(__file__))


def rows(name):
    with open(os.path.join(HERE, name), newline="") as f:
        return list(csv.DictReader(f))


def g(r):
    return float(r["gate_passings_per_100_cycles"])


def coll(r):
    return int(r["collisions"]) * 1000 / (int(r["robots"]) * int(r["cycles"]))


paper = rows("paper-aggregate.csv")
flex = [r for r in paper if r["block"] == "flexible"]
fixed = [r for r in paper if r["block"] == "fixed"]

print("== Section 1: gate passings against eps_trans, flexible block (500 runs)")
x = [float(r["epsilon_trans_permille"]) for r in flex]
lr = stats.linregress(x, [g(r) for r in flex])
print(f"slope {lr.slope:.4f} per permille, correlation {lr.rvalue:.3f}, p {lr.pvalue:.2f}")

print("== Section 2: collisions per robot per 1,000 cycles")
for b in ["flexible", "fixed", "mold"]:
    c = [coll(r) for r in paper if r["block"] == b]
    print(f"{b}: median {st.median(c):.1f}, runs below 5: {sum(v < 5 for v in c)} of {len(c)}")

print("== Section 3: runs that share a seed are correlated")
f10 = [g(r) for r in fixed if int(r["seed"]) <= 10]
f11 = [g(r) for r in fixed if int(r["seed"]) > 10]
print(f"paper sweep, fixed GPM: seeds 1-10 mean {st.mean(f10):.3f}, seeds 11-500 mean {st.mean(f11):.3f}")
shared = rows("question-shared-seeds-aggregate.csv")
sflex = [r for r in shared if r["block"] == "flexible-range"]
sfixed = {int(r["seed"]): g(r) for r in shared if r["block"] == "fixed"}
seeds = sorted({int(r["seed"]) for r in sflex})
groups = [[g(r) for r in sflex if int(r["seed"]) == s] for s in seeds]
anova = stats.f_oneway(*groups)
within = st.mean(st.variance(v) for v in groups)
means = [st.mean(v) for v in groups]
print(f"shared seeds, flexible over seeds: ANOVA F = {anova.statistic:.2f}, p = {anova.pvalue:.2g}")
print(f"sd of seed means {st.stdev(means):.3f}; independent runs would give {(within / len(groups[0])) ** 0.5:.3f}")
d = [m - sfixed[s] for s, m in zip(seeds, means)]
t = stats.ttest_1samp(d, 0)
print(f"paired by seed (flexible seed mean - fixed, {len(d)} seeds): {st.mean(d):+.4f}, p = {t.pvalue:.2f}")

print("== Section 3: independent seeds, the range 0.42-1.15 permille")
q = rows("question-aggregate.csv")
qflex = [r for r in q if r["block"] == "flexible-range"]
qfixed = [r for r in q if r["block"] == "fixed"]
lr = stats.linregress([float(r["epsilon_trans_permille"]) for r in qflex], [g(r) for r in qflex])
print(f"slope {lr.slope:.3f} per permille, p = {lr.pvalue:.2f}")
fxm = st.mean(g(r) for r in qfixed)
pts = [p for p in rows("question-points.csv") if p["block"] == "flexible-range"]
above = sum(float(p["mean_gate_passings_per_100_cycles"]) > fxm for p in pts)
print(f"settings with a flexible mean above fixed ({fxm:.3f}): {above} of {len(pts)}")

print("== Section 3: the end points of eps_trans, 100 independent runs each, against fixed seeds 101-540")
ends = rows("epsends-aggregate.csv")
other = [g(r) for r in qfixed if int(r["seed"]) > 100]
for eps in ["0.0100", "2.0000"]:
    v = [g(r) for r in ends if r["epsilon_trans_permille"] == eps]
    u = stats.mannwhitneyu(v, other)
    print(f"eps_trans {eps} permille: mean {st.mean(v):.3f} vs {st.mean(other):.3f}, Mann-Whitney p = {u.pvalue:.2g}")

print("== Section 4: t_fit 51 against 50, both modes pooled")
tf = rows("tfit-aggregate.csv")
a = [g(r) for r in tf if "t_fit=51" in r["point"]]
b = [g(r) for r in tf if "t_fit=50" in r["point"]]
u = stats.mannwhitneyu(a, b)
print(f"gate passings {st.mean(a):.3f} vs {st.mean(b):.3f} ({st.mean(a) - st.mean(b):+.3f}), Mann-Whitney p = {u.pvalue:.2f}")
