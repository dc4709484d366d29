#!/usr/bin/env python3
"""The tables of docs/RESULTS.md §1 (the fitness books) and §5 (the controls), from the
committed aggregates in docs/results/issue41/ (standard library only):

    python3 docs/results/issue41/tables.py
"""
import csv, statistics
from pathlib import Path

HERE = Path(__file__).parent
TERMS = ["gate", "collisions", "not_moving", "inherited", "reset"]


def rows(name):
    return list(csv.DictReader(open(HERE / name)))


def num(r, k):
    return float(r[k])


def books_table():
    print("## §1 The fitness books\n")
    print("| setting | runs | gate passings / 100 cycles (swarm) | median collisions / robot / 1,000 | mean fitness | of it: gate | collisions | not moving | inherited | inherited share | kept |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    sets = [("books-literal-aggregate.csv", None, "paper-literal: byte reading, t_repr 100"),
            ("books-trepr-aggregate.csv", "brain.t_repr=100", "gene reading, t_repr 100"),
            ("books-trepr-aggregate.csv", "brain.t_repr=200", "gene reading, t_repr 200"),
            ("books-trepr-aggregate.csv", "brain.t_repr=400", "defaults (gene reading, t_repr 400)"),
            ("books-trepr-aggregate.csv", "brain.t_repr=800", "gene reading, t_repr 800"),
            ("books-wall-aggregate.csv", "brain.t_repr=100", "wall followers, no mutation, t_repr 100"),
            ("books-wall-aggregate.csv", "brain.t_repr=400", "wall followers, no mutation, t_repr 400")]
    for f, point, label in sets:
        rs = [r for r in rows(f) if point is None or point in r["point"].split("+")]
        n = len(rs)
        mean = lambda k: statistics.mean(num(r, k) for r in rs)
        gross = sum(abs(mean(f"books_{t}")) for t in TERMS)
        print(f"| {label} | {n} | {mean('gate_passings_per_100_cycles'):.3f} | "
              f"{statistics.median(num(r, 'collisions_per_robot_per_1000') for r in rs):.2f} | "
              f"{mean('mean_fitness'):.2f} | {mean('books_gate'):+.2f} | {mean('books_collisions'):+.2f} | "
              f"{mean('books_not_moving'):+.2f} | {mean('books_inherited'):+.2f} | "
              f"{mean('books_inherited') / gross:.0%} | {sum(r['kept'] == 'true' for r in rs)}/{n} |")
    # What a gate passing is worth in the stock: the gate part per passing per robot and cycle.
    allr = [r for f in dict.fromkeys(f for f, _, _ in sets) for r in rows(f)]
    ratio = [num(r, "books_gate") / (num(r, "gate_passings_per_100_cycles") / 100 / num(r, "robots"))
             for r in allr if num(r, "gate_passings_per_100_cycles") > 0]
    print(f"\nA gate passing adds to the mean fitness (stock) a median of {statistics.median(ratio):.0f} "
          f"per (passing per robot per cycle) over these {len(ratio)} runs.")


def controls_table():
    print("\n## §5 Controls beside evolution\n")
    print("| arm | runs | kept | sensor-guided at some time | gate passings / 100 cycles | median collisions / robot / 1,000 | mean fitness |")
    print("|---|---|---|---|---|---|---|")
    arms = [("confirm-defaults-aggregate.csv", None, "evolution, defaults"),
            ("confirm-candidate-aggregate.csv", None, "evolution, candidate (hardening 5, margin 10)")]
    for block in ("no_selection", "random_search", "always_move", "wall_follower", "avoider"):
        arms.append(("controls-aggregate.csv", block, block.replace("_", " ")))
    for f, block, label in arms:
        rs = [r for r in rows(f) if block is None or r["block"] == block]
        for mode in sorted({r["mode"] for r in rs}):
            sel = [r for r in rs if r["mode"] == mode]
            n = len(sel)
            print(f"| {label}, {mode} | {n} | {sum(r['kept'] == 'true' for r in sel) / n:.0%} | "
                  f"{sum(r['sensor_guided_gate_passing'] == 'true' for r in sel) / n:.0%} | "
                  f"{statistics.mean(num(r, 'gate_passings_per_100_cycles') for r in sel):.3f} | "
                  f"{statistics.median(num(r, 'collisions_per_robot_per_1000') for r in sel):.2f} | "
                  f"{statistics.mean(num(r, 'mean_fitness') for r in sel):.2f} |")


if __name__ == "__main__":
    books_table()
    controls_table()
