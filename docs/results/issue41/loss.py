#!/usr/bin/env python3
"""Why learnt behaviour is lost (issue 41): the loss probe's analyses (loss.json, written by
`evoswarm run|sweep --set record.loss_probe=true`) of a sweep's runs, as one table per GPM.

    python3 docs/results/issue41/loss.py SWEEP_DIR [SWEEP_DIR ...]

Standard library only. For every run that lost sensor-guided gate passing, the probe's rates in
the 30,000 cycles before the loss and in as many after; medians over those runs. And where the
genomes after the loss come from: descendants of the robots that passed the gate in the last
1,000 cycles that held, or of the others.
"""
import json, statistics, sys
from pathlib import Path

RATES = [
    ("gate_passings_per_100_cycles", "gate passings / 100 cycles", 2),
    ("collisions_per_robot_per_1000", "collisions / robot / 1,000", 2),
    ("gate_collision_share", "share of collisions at the gate", 2),
    ("passer_displaced_share", "passers' adoptions of a non-passer's genome", 2),
    ("passer_mutation_share", "passers' periods with a mutation", 2),
    ("move_standing_share", "Move cycles standing (Move(0))", 3),
    ("not_move_share", "robot-cycles not on a Move", 2),
    ("dodged_snapshot_share", "snapshots dodged", 3),
]


def runs(dirs):
    for d in dirs:
        for loss in sorted(Path(d).rglob("loss.json")):
            summary = json.loads((loss.parent / "summary.json").read_text())
            yield summary, json.loads(loss.read_text())["analysis"]


def main():
    groups = {}
    for s, a in runs(sys.argv[1:]):
        groups.setdefault(s["mode"], []).append((s, a))
    for mode, rs in groups.items():
        lost = [a for _, a in rs if a["lost_at"] is not None and a["before"] and a["after"]]
        kept = sum(s["behaviour"]["kept"] for s, _ in rs)
        held = sum(bool(s["behaviour"]["held"]) for s, _ in rs)
        print(f"\n### {mode} GPM: {len(rs)} runs, {held} held sensor-guided gate passing, "
              f"{kept} kept it, {len(lost)} lost it (median cycle "
              f"{statistics.median([a['lost_at'] for a in lost]) if lost else '-'})\n")
        print("| measure (median over the runs that lost it) | 30,000 cycles before | 30,000 after | whole run, all runs |")
        print("|---|---|---|---|")
        for key, name, digits in RATES:
            b = statistics.median([a["before"][key] for a in lost]) if lost else float("nan")
            f = statistics.median([a["after"][key] for a in lost]) if lost else float("nan")
            w = statistics.median([a["run"][key] for _, a in rs])
            print(f"| {name} | {b:.{digits}f} | {f:.{digits}f} | {w:.{digits}f} |")
        traced = [a for a in lost if a["later_robots"]]
        if traced:
            passers = [a["passers_at_last_hold"] for a in traced]
            share = [a["later_from_passers"] / a["later_robots"] for a in traced]
            all_passers = sum(x == 1.0 for x in share)
            print(f"\nAt the last 1,000 cycles that held, a median of {statistics.median(passers)} "
                  f"robots of {traced[0]['later_robots']} had passed the gate. 30,000 cycles after "
                  f"the loss, a median share of {statistics.median(share):.0%} of the genomes "
                  f"descend from those passers' genomes ({all_passers} of {len(traced)} runs: all of them).")


if __name__ == "__main__":
    main()
