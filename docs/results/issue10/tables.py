#!/usr/bin/env python3
"""Prints the tables of docs/RESULTS.md (corrected model, issue 10) from the committed CSVs in
this folder and, for the old model, in docs/results/ (no rerun; standard library only).

    python3 docs/results/issue10/tables.py
"""
import csv
import pathlib
import statistics as st

HERE = pathlib.Path(__file__).parent
OLD = HERE.parent
CLASSES = ["standing", "blind_bouncing", "sensing_bouncing", "blind_circling",
           "collision_avoidance", "gate_passing"]


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def num(r, k):
    return float(r[k])


def mean(xs):
    xs = list(xs)
    return sum(xs) / len(xs) if xs else float("nan")


def share(rs, pred):
    return 100.0 * sum(1 for r in rs if pred(r)) / len(rs) if rs else float("nan")


def block_figures(rs, new):
    """Mean gate passings, mean fitness, % in the paper's gate groups, and the diagnostics."""
    out = {
        "runs": len(rs),
        "gate": mean(num(r, "gate_passings_per_100_cycles") for r in rs),
        "fitness": mean(num(r, "mean_fitness") for r in rs),
        "group": share(rs, lambda r: r["gate_passing_group"] == "true"),
        "coll": st.median(num(r, "collisions") / num(r, "robots") / num(r, "cycles") * 1000
                          for r in rs),
    }
    if new:
        out["best_senses"] = share(rs, lambda r: r["best_senses"] == "true")
        out["sensing"] = 100 * mean(num(r, "sensing_share") for r in rs)
        out["bw_gate"] = mean(num(r, "best_window_gate_passings_per_100_cycles") for r in rs)
        out["classes"] = {c: share(rs, lambda r, c=c: r["class"] == c) for c in CLASSES}
    return out


def paper_table():
    old = rows(OLD / "paper-aggregate.csv")
    new = rows(HERE / "paper-aggregate.csv")
    paper = {"flexible": (0.79, 12.86), "fixed": (0.77, 13.16), "mold": (None, None)}
    print("| block | paper: gate passings / fitness | old model | corrected model |")
    print("|---|---|---|---|")
    for b in ["flexible", "fixed", "mold"]:
        o = block_figures([r for r in old if r["block"] == b], False)
        n = block_figures([r for r in new if r["block"] == b], True)
        pg, pf = paper[b]
        ptxt = f"{pg} / {pf}" if pg else "below both (Fig. 11)"
        print(f"| {b} | {ptxt} | {o['gate']:.3f} / {o['fitness']:.2f} ({o['runs']} runs) "
              f"| {n['gate']:.3f} / {n['fitness']:.2f} ({n['runs']} runs) |")
    print()
    print("| block | runs in the paper's gate groups: paper / old / corrected | median collisions per robot per 1,000 cycles: old / corrected | best robot senses at the end | mean sensing share | mean best-window gate passings |")
    print("|---|---|---|---|---|---|")
    for b in ["flexible", "fixed", "mold"]:
        o = block_figures([r for r in old if r["block"] == b], False)
        n = block_figures([r for r in new if r["block"] == b], True)
        paper_share = {"flexible": "45 % (with fixed)", "fixed": "45 % (with flexible)", "mold": "29 %"}[b]
        print(f"| {b} | {paper_share} / {o['group']:.1f} % / {n['group']:.1f} % | {o['coll']:.1f} / {n['coll']:.1f} "
              f"| {n['best_senses']:.1f} % | {n['sensing']:.1f} % | {n['bw_gate']:.3f} |")
    print()
    print("Behaviour classes of the best window, share of runs (corrected model):")
    print()
    print("| block | " + " | ".join(CLASSES) + " |")
    print("|---|" + "---|" * len(CLASSES))
    for b in ["flexible", "fixed", "mold"]:
        n = block_figures([r for r in new if r["block"] == b], True)
        print(f"| {b} | " + " | ".join(f"{n['classes'][c]:.1f} %" for c in CLASSES) + " |")
    both = [r for r in new if r["block"] in ("flexible", "fixed")]
    m = block_figures(both, True)
    print()
    print(f"M (fixed and flexible together, {m['runs']} runs): best robot senses in "
          f"{m['best_senses']:.1f} %, median collisions {m['coll']:.1f} per robot per 1,000 "
          f"cycles, {m['group']:.1f} % in the paper's gate groups.")
    flex = [r for r in new if r["block"] == "flexible"]
    fixed_gate = block_figures([r for r in new if r["block"] == "fixed"], True)["gate"]
    eps = sorted({r["epsilon_trans_permille"] for r in flex}, key=float)
    above = [e for e in eps
             if mean(num(r, "gate_passings_per_100_cycles") for r in flex
                     if r["epsilon_trans_permille"] == e) > fixed_gate]
    inside = [e for e in eps if 0.42 <= float(e) <= 1.15]
    print(f"ε_trans settings where the flexible mean beats the fixed mean: {len(above)} of {len(eps)}; "
          f"inside 0.42‰–1.15‰: {len([e for e in above if e in inside])} of {len(inside)}.")


def simple_table(title, files):
    print(title)
    print()
    print("| experiment | runs | gate passings / 100 cycles | mean fitness | median collisions / robot / 1,000 cycles | best robot senses | mean sensing share | best-window gate passings | classes |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label, path, point in files:
        if not path.exists():
            print(f"| {label} | (missing: {path.name}) |")
            continue
        rs = [r for r in rows(path) if point is None or r["point"] == point]
        if not rs:
            continue
        n = block_figures(rs, True)
        cls = ", ".join(f"{c} {v:.0f} %" for c, v in n["classes"].items() if v > 0)
        print(f"| {label} | {n['runs']} | {n['gate']:.3f} | {n['fitness']:.2f} | {n['coll']:.2f} "
              f"| {n['best_senses']:.0f} % | {n['sensing']:.0f} % | {n['bw_gate']:.3f} | {cls} |")
    print()


def invasion_table():
    print("Invasion, from each run's time series (`trajectory_of_runs.py`; medians over runs):")
    print()
    print("| start | mode | runs | ≥ 50 % sensing at cycle 2,000 | gate passings / 100 cycles in cycles 0–1k, 1k–5k, 5k–10k, 10k–50k, 50k–150k, 150k–300k | collisions / robot / 1,000 cycles in the same stretches | ≥ 50 % sensing at the end |")
    print("|---|---|---|---|---|---|---|")
    for name in ["invasion-wall-follower", "invasion-avoider", "erosion-wall-follower"]:
        p = HERE / f"{name}-trajectory.csv"
        if not p.exists():
            continue
        rs = rows(p)
        for mode in sorted({r["point"] for r in rs}):
            r = [x for x in rs if x["point"] == mode]
            med = lambda k: st.median(float(x[k]) for x in r)
            spread = sum(float(x["sensing_at_2000"]) >= 0.5 for x in r)
            end = sum(float(x["sensing_at_300000"]) >= 0.5 for x in r)
            stretches = ["0_1000", "1000_5000", "5000_10000", "10000_50000", "50000_150000",
                         "150000_300000"]
            gates = ", ".join(f"{med('gate_' + k):.2f}" for k in stretches)
            colls = ", ".join(f"{med('collisions_' + k):.1f}" for k in stretches)
            print(f"| {name} | {mode} | {len(r)} | {spread} | {gates} | {colls} | {end} |")
    print()


def trepr_table():
    p = HERE / "trepr-points.csv"
    if not p.exists():
        return
    print("Reproduction period (corrected model, 10 seeds per point):")
    print()
    print("| point | gate passings / 100 cycles | mean fitness | median collisions | best robot senses | sensing share | classes |")
    print("|---|---|---|---|---|---|---|")
    for r in rows(p):
        cls = ", ".join(f"{c} {100 * float(r['share_' + c]):.0f} %" for c in CLASSES
                        if float(r["share_" + c]) > 0)
        print(f"| {r['point']} | {float(r['mean_gate_passings_per_100_cycles']):.3f} | "
              f"{float(r['mean_fitness']):.2f} | {float(r['median_collisions_per_robot_per_1000']):.2f} | "
              f"{100 * float(r['share_best_senses']):.0f} % | {100 * float(r['mean_sensing_share']):.0f} % | {cls} |")
    print()


if __name__ == "__main__":
    if (HERE / "paper-aggregate.csv").exists():
        paper_table()
        print()
    simple_table("Hand-written swarms, mutation off (10 seeds each):", [
        ("always-Move", HERE / "baseline-always-move-aggregate.csv", None),
        ("Fig. 5a avoider at full speed", HERE / "baseline-avoider-aggregate.csv", None),
        ("wall follower", HERE / "baseline-wall-follower-aggregate.csv", None),
    ])
    simple_table("One hand-written robot among 29 that start as the paper's (20 seeds each):", [
        ("wall follower, fixed", HERE / "invasion-wall-follower-aggregate.csv", "brain.mode=fixed"),
        ("wall follower, flexible", HERE / "invasion-wall-follower-aggregate.csv", "brain.mode=flexible"),
        ("avoider, fixed", HERE / "invasion-avoider-aggregate.csv", "brain.mode=fixed"),
        ("avoider, flexible", HERE / "invasion-avoider-aggregate.csv", "brain.mode=flexible"),
    ])
    simple_table("30 wall followers with the paper's mutation (erosion; 10 seeds each):", [
        ("fixed", HERE / "erosion-wall-follower-aggregate.csv", "brain.mode=fixed"),
        ("flexible", HERE / "erosion-wall-follower-aggregate.csv", "brain.mode=flexible"),
    ] + [(f"fixed, ε = {e}", HERE / "erosion-eps-aggregate.csv",
          f"brain.mode=fixed+brain.behaviour_mutation.epsilon={e}")
         for e in ["0.0005", "0.001", "0.002", "0.005"]])
    invasion_table()
    trepr_table()
