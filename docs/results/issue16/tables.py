#!/usr/bin/env python3
"""Prints the issue-16 tables of docs/RESULTS.md from aggregate.csv in this folder (no rerun;
standard library only). The sweep that wrote it:

    evoswarm sweep --vary brain.mode=flexible,fixed --vary brain.selection=epochs,encounters \
      --vary brain.memory=false,true --vary brain.recombination=0,0.5 --runs 30 --jobs 2 \
      --out sweeps/issue16

  and, for the erosion table (erosion-trajectory.csv, from trajectory_of_runs.py):

    evoswarm sweep --vary brain.mode=fixed --vary brain.selection=epochs,encounters \
      --vary brain.memory=false,true --vary brain.recombination=0,0.5 \
      --set start.behaviour_file='"docs/results/baselines/wall-follower.marb"' --runs 10 \
      --jobs 2 --out sweeps/erosion16
    python3 docs/results/issue10/trajectory_of_runs.py sweeps/erosion16 > erosion-trajectory.csv

    python3 docs/results/issue16/tables.py
"""
import csv
import math
import pathlib
import statistics as st

HERE = pathlib.Path(__file__).parent
CLASSES = ["standing", "blind_bouncing", "sensing_bouncing", "blind_circling",
           "collision_avoidance", "gate_passing"]
FACTORS = ["brain.selection", "brain.memory", "brain.recombination"]


def rows():
    with open(HERE / "aggregate.csv") as f:
        out = list(csv.DictReader(f))
    for r in out:
        r.update(dict(kv.split("=", 1) for kv in r["point"].split("+")))
    return out


def coll(r):
    return float(r["collisions_per_robot_per_1000"])


def gate(r):
    return float(r["gate_passings_per_100_cycles"])


def mann_whitney(a, b):
    """U of a, two-sided p (normal approximation, tie and continuity corrected, as SciPy's
    asymptotic method), rank-biserial r."""
    pooled = sorted([(x, 0) for x in a] + [(x, 1) for x in b])
    n, na, nb = len(pooled), len(a), len(b)
    ranks_a, ties, i = 0.0, 0.0, 0
    while i < n:
        j = i
        while j + 1 < n and pooled[j + 1][0] == pooled[i][0]:
            j += 1
        avg = (i + j) / 2 + 1
        t = j - i + 1
        ties += t ** 3 - t
        ranks_a += avg * sum(1 for k in range(i, j + 1) if pooled[k][1] == 0)
        i = j + 1
    u = ranks_a - na * (na + 1) / 2
    mu = na * nb / 2
    sigma = math.sqrt(na * nb / 12 * ((n + 1) - ties / (n * (n - 1))))
    z = (abs(u - mu) - 0.5) / sigma if sigma > 0 else 0.0
    p = min(1.0, 2 * (1 - st.NormalDist().cdf(max(z, 0.0)))) if sigma > 0 else 1.0
    return u, p, 2 * u / (na * nb) - 1


def label(v):
    return f"{v['brain.selection']}, memory {v['brain.memory']}, recombination {v['brain.recombination']}"


def variants(rs):
    keys = []
    for r in rs:
        k = tuple(r[f] for f in FACTORS)
        if k not in keys:
            keys.append(k)
    return keys


def settings_table(rs):
    print("| GPM | selection | memory | recombination | runs | gate passings / 100 cycles (mean ± sd) | "
          "mean fitness | median collisions / robot / 1,000 | sensing share | best-window gate | "
          "gate-passing groups | classes: blind / sensing bouncing / avoidance / gate passing |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for mode in ["flexible", "fixed"]:
        for k in variants(rs):
            sel = [r for r in rs if r["brain.mode"] == mode and tuple(r[f] for f in FACTORS) == k]
            g = [gate(r) for r in sel]
            cls = {c: 100 * sum(r["class"] == c for r in sel) / len(sel) for c in CLASSES}
            print(f"| {mode} | {k[0]} | {k[1]} | {k[2]} | {len(sel)} | {st.mean(g):.3f} ± {st.stdev(g):.3f} "
                  f"| {st.mean(float(r['mean_fitness']) for r in sel):.2f} "
                  f"| {st.median(coll(r) for r in sel):.1f} "
                  f"| {100 * st.mean(float(r['sensing_share']) for r in sel):.1f} % "
                  f"| {st.mean(float(r['best_window_gate_passings_per_100_cycles']) for r in sel):.3f} "
                  f"| {100 * sum(r['gate_passing_group'] == 'true' for r in sel) / len(sel):.0f} % "
                  f"| {cls['blind_bouncing']:.0f} / {cls['sensing_bouncing']:.0f} / "
                  f"{cls['collision_avoidance']:.0f} / {cls['gate_passing']:.0f} % |")
    print()


def question_table(rs):
    print("| selection, memory, recombination | flexible − fixed, gate passings (MW p, r) | "
          "flexible − fixed, collisions (MW p, r) |")
    print("|---|---|---|")
    for k in variants(rs):
        v = dict(zip(FACTORS, k))
        fl = [r for r in rs if r["brain.mode"] == "flexible" and tuple(r[f] for f in FACTORS) == k]
        fx = [r for r in rs if r["brain.mode"] == "fixed" and tuple(r[f] for f in FACTORS) == k]
        cells = []
        for f in (gate, coll):
            a, b = [f(r) for r in fl], [f(r) for r in fx]
            _, p, rb = mann_whitney(a, b)
            cells.append(f"{st.mean(a) - st.mean(b):+.3f} (p = {p:.3f}, r = {rb:+.2f})")
        print(f"| {label(v)} | {cells[0]} | {cells[1]} |")
    print()


def effects_table(rs):
    print("| factor (pooled over the other factors and both GPMs) | off → on: gate passings (MW p, r) | "
          "off → on: collisions (MW p, r) | off → on: sensing share |")
    print("|---|---|---|---|")
    offs = {"brain.selection": "epochs", "brain.memory": "false", "brain.recombination": "0"}
    for f in FACTORS:
        off = [r for r in rs if r[f] == offs[f]]
        on = [r for r in rs if r[f] != offs[f]]
        cells = []
        for m in (gate, coll):
            a, b = [m(r) for r in on], [m(r) for r in off]
            _, p, rb = mann_whitney(a, b)
            cells.append(f"{st.mean(b):.3f} → {st.mean(a):.3f} (p = {p:.4f}, r = {rb:+.2f})")
        sh = [100 * st.mean(float(r["sensing_share"]) for r in g) for g in (off, on)]
        print(f"| {f} ({len(off)} v {len(on)} runs) | {cells[0]} | {cells[1]} | {sh[0]:.1f} → {sh[1]:.1f} % |")
    print()


def erosion_table():
    """All 30 robots start as wall followers (fixed GPM, the paper's mutation): how long the
    behaviour lasts under each mechanism (medians over the runs of each setting)."""
    with open(HERE / "erosion-trajectory.csv") as f:
        tr = list(csv.DictReader(f))
    stretches = ["0_1000", "1000_5000", "5000_10000", "10000_50000", "50000_150000", "150000_300000"]
    print("| selection, memory, recombination | runs | ≥ 50 % sensing at cycle 10,000 / 50,000 / 300,000 | "
          "median gate passings / 100 cycles in 0–1k, 1k–5k, 5k–10k, 10k–50k, 50k–150k, 150k–300k | "
          "median collisions / robot / 1,000 cycles, same stretches |")
    print("|---|---|---|---|---|")
    points = []
    for r in tr:
        if r["point"] not in points:
            points.append(r["point"])
    for p in points:
        sel = [r for r in tr if r["point"] == p]
        v = dict(kv.split("=", 1) for kv in p.split("+"))
        at = [sum(float(r[f"sensing_at_{c}"]) >= 0.5 for r in sel) for c in (10000, 50000, 300000)]
        gates = ", ".join(f"{st.median(float(r['gate_' + s]) for r in sel):.2f}" for s in stretches)
        colls = ", ".join(f"{st.median(float(r['collisions_' + s]) for r in sel):.1f}" for s in stretches)
        print(f"| {label(v)} | {len(sel)} | {at[0]} / {at[1]} / {at[2]} | {gates} | {colls} |")
    print()


if __name__ == "__main__":
    rs = rows()
    settings_table(rs)
    question_table(rs)
    effects_table(rs)
    erosion_table()
