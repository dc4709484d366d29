#!/usr/bin/env python3
"""Per run of a sweep folder: how the swarm's behaviour develops over the run, from each run's
timeseries.csv (sensing share at given cycles, gate passings per 100 cycles and collisions per
robot per 1,000 cycles in given stretches). Writes one CSV row per run to standard output.

    python3 docs/results/issue10/trajectory_of_runs.py SWEEP_DIR > OUT.csv

Used for the invasion and erosion experiments of docs/RESULTS.md (their run folders are not
committed; the CSVs this prints are)."""
import csv
import pathlib
import sys

STRETCHES = [(0, 1_000), (1_000, 5_000), (5_000, 10_000), (10_000, 50_000), (50_000, 150_000),
             (150_000, 300_000)]
AT = [2_000, 10_000, 50_000, 300_000]


def main(root):
    out = csv.writer(sys.stdout)
    out.writerow(["block", "point", "seed"]
                 + [f"sensing_at_{c}" for c in AT]
                 + [f"gate_{a}_{b}" for a, b in STRETCHES]
                 + [f"collisions_{a}_{b}" for a, b in STRETCHES])
    for ts in sorted(pathlib.Path(root, "runs").glob("*/*/seed-*/timeseries.csv"),
                     key=lambda p: (p.parts[-4], p.parts[-3], int(p.parts[-2][5:]))):
        rows = list(csv.DictReader(open(ts)))
        robots = 30
        at = {int(r["cycle"]): float(r["sensing_share"]) for r in rows}
        line = [ts.parts[-4], ts.parts[-3], ts.parts[-2][5:]]
        line += [f"{at.get(c, float('nan')):.3f}" for c in AT]
        for key, scale in (("gate_passings", 100.0), ("collisions", 1000.0 / robots)):
            for a, b in STRETCHES:
                sel = [r for r in rows if a < int(r["cycle"]) <= b]
                cycles = len(sel) * (int(rows[1]["cycle"]) - int(rows[0]["cycle"])) if sel else 0
                total = sum(int(r[key]) for r in sel)
                line.append(f"{total * scale / cycles:.3f}" if cycles else "nan")
        out.writerow(line)


if __name__ == "__main__":
    main(sys.argv[1])
