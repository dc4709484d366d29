#!/usr/bin/env python3
"""Regenerates the tables of docs/RESULTS.md from the committed sweep aggregates (no rerun).

Usage: python3 docs/results/tables.py   (from the repository root; standard library only)
"""
import csv
import os
import statistics as st

HERE = os.path.dirname(os.path.abspath(__file__))


def rows(name):
    with open(os.path.join(HERE, name), newline="") as f:
        return list(csv.DictReader(f))


def f(x, d=2):
    return f"{x:.{d}f}"


def paper_table():
    agg = rows("paper-aggregate.csv")
    pts = rows("paper-points.csv")
    flex_pts = [p for p in pts if p["block"] == "flexible"]
    fixed = [r for r in agg if r["block"] == "fixed"]
    mold = [r for r in agg if r["block"] == "mold"]
    flex = [r for r in agg if r["block"] == "flexible"]
    g = lambda rs: [float(r["gate_passings_per_100_cycles"]) for r in rs]
    fit = lambda rs: [float(r["mean_fitness"]) for r in rs]
    share = lambda rs: 100.0 * sum(r["gate_passing_group"] == "true" for r in rs) / len(rs)
    # The paper averages per-setting means over the 50 settings.
    flex_g = st.mean(float(p["mean_gate_passings_per_100_cycles"]) for p in flex_pts)
    flex_f = st.mean(float(p["mean_fitness"]) for p in flex_pts)
    fixed_g, fixed_f = st.mean(g(fixed)), st.mean(fit(fixed))
    in_range = [p for p in flex_pts if 0.42 <= float(p["epsilon_trans_permille"]) <= 1.15]
    beats = sum(float(p["mean_gate_passings_per_100_cycles"]) > fixed_g for p in in_range)
    above = sum(float(p["mean_gate_passings_per_100_cycles"]) > fixed_g for p in flex_pts)
    print("| figure | paper | ours |")
    print("|---|---|---|")
    print(f"| mean gate passings per 100 cycles, flexible GPM (mean over the 50 ε_trans settings) | 0.79 | {f(flex_g, 3)} |")
    print(f"| mean gate passings per 100 cycles, fixed GPM with M (ε = 5‰) | 0.77 | {f(fixed_g, 3)} |")
    print(f"| mean gate passings per 100 cycles, M_old (ours: a stand-in) | below both (Fig. 11) | {f(st.mean(g(mold)), 3)} |")
    print(f"| mean fitness, flexible GPM | 12.86 | {f(flex_f)} |")
    print(f"| mean fitness, fixed GPM with M | 13.16 | {f(fixed_f)} |")
    print(f"| mean fitness, M_old | below both (Fig. 11) | {f(st.mean(fit(mold)))} |")
    print(f"| runs in the gate-passing groups (> 0.8 per 100 cycles), M (fixed or flexible) | 45 % | {f(share(flex + fixed), 1)} % (flexible {f(share(flex), 1)} %, fixed {f(share(fixed), 1)} %) |")
    print(f"| runs in the gate-passing groups, M_old | 29 % | {f(share(mold), 1)} % |")
    print(f"| ε_trans settings in 0.42‰..1.15‰ where flexible beats fixed on gate passings | all but one | {beats} of {len(in_range)} |")
    print(f"| ε_trans settings (of 50) where flexible beats fixed | \"most\" | {above} of {len(flex_pts)} |")
    print()
    print("Runs per block: flexible", len(flex), "(50 × 10), fixed", len(fixed), ", M_old", len(mold))


def variant_table(name, title):
    pts = rows(name)
    agg = rows(name.replace("points", "aggregate"))
    print(f"| {title} | runs | gate passings / 100 cycles (mean ± sd) | mean fitness (mean ± sd) | in gate-passing groups | collisions per robot per 1,000 cycles (median) |")
    print("|---|---|---|---|---|---|")
    for p in pts:
        coll = [int(r["collisions"]) * 1000 / (int(r["robots"]) * int(r["cycles"])) for r in agg if r["point"] == p["point"]]
        print(
            f"| {p['point']} | {p['runs']} | {f(float(p['mean_gate_passings_per_100_cycles']), 3)} ± {f(float(p['sd_gate_passings']), 3)}"
            f" | {f(float(p['mean_fitness']))} ± {f(float(p['sd_fitness']))} | {f(100 * float(p['share_gate_passing_group']), 0)} % | {f(st.median(coll), 1)} |"
        )


if __name__ == "__main__":
    for name, fn in [
        ("paper-aggregate.csv", paper_table),
        ("trepr-points.csv", lambda: variant_table("trepr-points.csv", "reproduction period (fixed GPM)")),
        ("crash-points.csv", lambda: variant_table("crash-points.csv", "crash rule × GPM")),
        ("tfit-points.csv", lambda: variant_table("tfit-points.csv", "snapshot period × GPM")),
    ]:
        if os.path.exists(os.path.join(HERE, name)):
            print(f"## {name}\n")
            fn()
            print()
