#!/usr/bin/env python3
"""Why learnt behaviour is lost (issue 41): the loss probe's analyses of a sweep's runs, as one
table per GPM.

    python3 docs/results/issue41/loss.py SWEEP_DIR|LOSS.csv [...]    # the tables
    python3 docs/results/issue41/loss.py SWEEP_DIR --csv OUT.csv     # the per-run analyses, flat

A SWEEP_DIR's runs carry `loss.json` (`evoswarm sweep --set record.loss_probe=true`); a CSV is
what --csv wrote (the committed `docs/results/issue41/loss-*.csv`). Standard library only. For
every run that lost sensor-guided gate passing: the probe's rates in the 30,000 cycles before
the loss and in as many after, medians over those runs; and where the genomes 30,000 cycles
after the loss come from: descendants of the robots that passed the gate in the last 1,000
cycles that held, or of the others.
"""
import csv, json, statistics, sys
from pathlib import Path

RATES = [
    ("gate_passings_per_100_cycles", "gate passings / 100 cycles", 2),
    ("collisions_per_robot_per_1000", "collisions / robot / 1,000 cycles", 2),
    ("gate_collision_share", "crowding: share of collisions at the gate", 2),
    ("passer_displaced_share", "selection noise: passers' adoptions of a non-passer's genome", 2),
    ("passer_mutation_share", "mutation: passers' reproduction periods with a mutation", 2),
    ("move_standing_share", "loophole: Move cycles standing (Move(0))", 3),
    ("not_move_share", "robot-cycles not on a Move", 2),
    ("dodged_snapshot_share", "loophole: snapshots dodged", 3),
]
STRETCHES = ("before", "after", "run")


def flat(summary, analysis):
    row = {"mode": summary["mode"], "seed": summary["seed"], "kept": summary["behaviour"]["kept"],
           "held": bool(summary["behaviour"]["held"]), "lost_at": analysis["lost_at"]}
    for k in ("passers_at_last_hold", "later_from_passers", "later_robots"):
        row[k] = analysis[k]
    for s in STRETCHES:
        for key, _, _ in RATES:
            row[f"{s}.{key}"] = analysis[s][key] if analysis[s] else None
    return row


def read(args):
    for a in args:
        p = Path(a)
        if p.suffix == ".csv":
            for r in csv.DictReader(open(p)):
                row = {k: (None if v == "" else json.loads(v.lower()) if k not in ("mode",) else v)
                       for k, v in r.items()}
                row["arm"] = p.stem
                yield row
        else:
            for loss in sorted(p.rglob("loss.json")):
                summary = json.loads((loss.parent / "summary.json").read_text())
                row = flat(summary, json.loads(loss.read_text())["analysis"])
                yield row if "--csv" in sys.argv else {**row, "arm": p.name}


def tables(rows):
    groups = {}
    for r in rows:
        groups.setdefault((r["arm"], r["mode"]), []).append(r)
    for (arm, mode), rs in groups.items():
        lost = [r for r in rs if r["lost_at"] is not None and r["before.gate_passings_per_100_cycles"] is not None
                and r["after.gate_passings_per_100_cycles"] is not None]
        kept = sum(bool(r["kept"]) for r in rs)
        held = sum(bool(r["held"]) for r in rs)
        med = statistics.median([r["lost_at"] for r in lost]) if lost else "-"
        print(f"\n### {arm}, {mode} GPM: {len(rs)} runs, {held} held sensor-guided gate passing, {kept} kept it, "
              f"{len(lost)} lost it (median cycle {med})\n")
        print("| measure | 30,000 cycles before the loss | 30,000 after | whole run, all runs |")
        print("|---|---|---|---|")
        for key, name, digits in RATES:
            def m(s, among):
                v = [r[f"{s}.{key}"] for r in among if r[f"{s}.{key}"] is not None]
                return f"{statistics.median(v):.{digits}f}" if v else "-"
            print(f"| {name} | {m('before', lost)} | {m('after', lost)} | {m('run', rs)} |")
        traced = [r for r in lost if r["later_robots"]]
        if traced:
            passers = [r["passers_at_last_hold"] for r in traced]
            share = [r["later_from_passers"] / r["later_robots"] for r in traced]
            print(f"\nAt the last 1,000 cycles that held, a median of {statistics.median(passers)} robots of "
                  f"{traced[0]['later_robots']} had passed the gate (range {min(passers)}–{max(passers)}). "
                  f"30,000 cycles after the loss a median of {statistics.median(share):.0%} of the genomes "
                  f"descend from those passers' genomes; in {sum(x == 1.0 for x in share)} of {len(traced)} runs "
                  f"all of them, in {sum(x == 0.0 for x in share)} none.")


def main():
    args = sys.argv[1:]
    if "--csv" in args:
        i = args.index("--csv")
        out, args = args[i + 1], args[:i] + args[i + 2:]
        rows = list(read(args))
        w = csv.DictWriter(open(out, "w", newline=""), fieldnames=list(rows[0].keys()))
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if v is None else json.dumps(v) if not isinstance(v, str) else v) for k, v in r.items()})
        return
    tables(list(read(args)))


if __name__ == "__main__":
    main()
