#!/usr/bin/env python3
"""Sensor-guided gate passing, checked from a run's own files (issue 27's criterion).

For each run folder (one with timeseries.csv and summary.json) it prints: the best
30,000-cycle window by gate passings among the windows with fewer than 5 collisions per robot
per 1,000 cycles, and whether the run shows sensor-guided gate passing: that window has at
least 0.8 gate passings per 100 cycles (swarm total) and the fittest robot's automaton at the
end senses (summary.json `behaviour.best_senses`, which `evoswarm` decides exactly from
best.marb's conditions). Standard library only.

usage: guided.py RUN_DIR...          one CSV row per run folder
       guided.py --sweep SWEEP_DIR    one CSV row per run of a sweep (block, point, seed)
"""
import csv, json, os, sys

WINDOW, COLL, GATE = 30_000, 5.0, 0.8


def guided(run):
    rows = list(csv.DictReader(open(os.path.join(run, "timeseries.csv"))))
    s = json.load(open(os.path.join(run, "summary.json")))
    robots = s["robots"]
    cyc = [int(r["cycle"]) for r in rows]
    interval = cyc[0] if cyc else 1
    n = max(1, WINDOW // interval)
    gate = [int(r["gate_passings"]) for r in rows]
    coll = [int(r["collisions"]) for r in rows]
    best = None  # (gate per 100, coll per robot per 1000, from, to)
    g = c = 0
    for i in range(len(rows)):
        g += gate[i]
        c += coll[i]
        if i >= n:
            g -= gate[i - n]
            c -= coll[i - n]
        if i >= n - 1:
            cycles = n * interval
            cr = c * 1000 / cycles / robots
            gr = g * 100 / cycles
            if cr < COLL and (best is None or gr > best[0]):
                best = (gr, cr, cyc[i] - cycles + 1, cyc[i])
    senses = s["behaviour"]["best_senses"]
    ok = best is not None and best[0] >= GATE and senses
    return best, senses, ok, s["behaviour"]["run"]["collisions_per_robot_per_1000"]


def main(argv):
    sweep = bool(argv) and argv[0] == "--sweep"
    runs = argv
    if sweep:
        runs = [r for r, _, f in os.walk(os.path.join(argv[1], "runs")) if "summary.json" in f]
        # Definition order is not in the folder names: block, point, then seed number.
        runs.sort(key=lambda r: (r.split(os.sep)[-3], r.split(os.sep)[-2],
                                 int(r.split(os.sep)[-1][5:])))
    w = csv.writer(sys.stdout)
    head = ["block", "point", "seed"] if sweep else ["run"]
    w.writerow(head + ["guided_gate", "guided_collisions", "guided_from", "best_senses",
                       "sensor_guided_gate_passing", "run_collisions"])
    for r in runs:
        best, senses, ok, rc = guided(r)
        b = best or (0.0, float("nan"), 0, 0)
        name = r.split(os.sep)[-3:] if sweep else [r]
        if sweep:
            name[2] = name[2][5:]
        w.writerow(name + [f"{b[0]:.3f}", f"{b[1]:.2f}", b[2], senses, ok, f"{rc:.2f}"])


if __name__ == "__main__":
    main(sys.argv[1:])
