#!/usr/bin/env python3
"""Prints the tables of docs/RESULTS.md (issue 27: evolvability) from the committed CSVs in this
folder; no rerun, standard library only.

    python3 docs/results/issue27/tables.py

The CSVs: <sweep>-aggregate.csv (one row per run, as `evoswarm sweep` wrote it),
<sweep>-guided.csv (guided.py: the best calm window and sensor-guided gate passing, from each
run's timeseries.csv and summary.json), <bench>-trajectory.csv (issue10/trajectory_of_runs.py:
gate passings and collisions per stretch of the run).
"""
import csv
import pathlib
import statistics as st
from collections import defaultdict

HERE = pathlib.Path(__file__).parent
CLASSES = ["standing", "blind_bouncing", "sensing_bouncing", "blind_circling",
           "collision_avoidance", "gate_passing"]
SHORT = {"standing": "st", "blind_bouncing": "bb", "sensing_bouncing": "sb",
         "blind_circling": "bc", "collision_avoidance": "ca", "gate_passing": "gp"}


def rows(name):
    path = HERE / name
    if not path.exists():
        return []
    with open(path) as f:
        return list(csv.DictReader(f))


def keyed(point):
    """`brain.mode=fixed+brain.t_repr=400` → {'mode': 'fixed', 't_repr': '400'}."""
    out = {}
    for part in point.split("+"):
        if "=" in part:
            k, v = part.split("=", 1)
            out[k.split(".")[-1]] = v
    return out


def runs_of(sweep, reading=None):
    """Rows of a sweep joined with its guided rows, each with its grid keys."""
    agg = rows(f"{sweep}-aggregate.csv")
    guided = {(g["block"], g["point"], g["seed"]): g for g in rows(f"{sweep}-guided.csv")}
    out = []
    for r in agg:
        g = guided.get((r["block"], r["point"], r["seed"]))
        k = keyed(r["point"])
        k.setdefault("mode", r["mode"])
        if reading:
            k["scope"] = reading
        k["block"] = r["block"]
        out.append((k, r, g))
    return out


def f(r, key):
    return float(r[key])


def median(xs):
    xs = list(xs)
    return st.median(xs) if xs else float("nan")


def mean(xs):
    xs = list(xs)
    return sum(xs) / len(xs) if xs else float("nan")


def pct(n, d):
    return f"{100.0 * n / d:.0f} %" if d else "–"


def summary(rs):
    """(runs, gate, fitness, median collisions, best senses, sensing share, guided share,
    mean guided gate, classes)."""
    n = len(rs)
    guided = [g for _, _, g in rs if g]
    classes = defaultdict(int)
    for _, r, _ in rs:
        classes[r["class"]] += 1
    cls = ", ".join(f"{SHORT[c]} {100 * classes[c] // n}" for c in CLASSES if classes[c])
    return {
        "n": n,
        "gate": mean(f(r, "gate_passings_per_100_cycles") for _, r, _ in rs),
        "fitness": mean(f(r, "mean_fitness") for _, r, _ in rs),
        "coll": median(f(r, "collisions_per_robot_per_1000") for _, r, _ in rs),
        "senses": pct(sum(r["best_senses"] == "true" for _, r, _ in rs), n),
        "sensing": mean(f(r, "sensing_share") for _, r, _ in rs),
        "guided": sum(g["sensor_guided_gate_passing"] == "True" for g in guided),
        "guided_n": len(guided),
        "guided_gate": mean(float(g["guided_gate"]) for g in guided),
        "classes": cls,
    }


def cell_line(label, s):
    return (f"| {label} | {s['n']} | {s['gate']:.3f} | {s['fitness']:.2f} | {s['coll']:.1f} | "
            f"{s['senses']} | {100 * s['sensing']:.0f} % | {s['guided_gate']:.2f} | "
            f"**{pct(s['guided'], s['guided_n'])}** | {s['classes']} |")


HEAD = ("| cell | runs | gate passings / 100 cycles | mean fitness | median collisions / robot / 1,000 | "
        "best robot senses | sensing share | mean guided-window gate passings | sensor-guided gate passing | "
        "classes (%: st standing, bb/sb blind/sensing bouncing, bc blind circling, ca avoidance, gp gate passing) |")
RULE = "|---|---|---|---|---|---|---|---|---|---|"


def table(title, first):
    """The title and head of a table of `cell_line`s whose first column is `first`."""
    print(f"### {title}")
    print()
    print(HEAD.replace("| cell |", f"| {first} |"))
    print(RULE)


def factorial():
    allruns = runs_of("factorial-byte", "byte") + runs_of("factorial-gene", "gene")
    table("The factorial, every cell (10 seeds each)", "cell")
    order = lambda k: (k["scope"], k["universal"], int(k["t_repr"]), k["mode"], k["fresh_fitness"])
    cells = defaultdict(list)
    for run in allruns:
        k = run[0]
        cells[order(k)].append(run)
    for key in sorted(cells):
        label = f"{key[0]}, {key[1]}, t_repr {key[2]}, {key[3]}, fresh {key[4]}"
        print(cell_line(label, summary(cells[key])))
    print()
    table("Within the paper (fresh_fitness = never): both GPMs pooled, 20 runs per row",
          "reading, translator, t_repr")
    extra = runs_of("trepr-gene", "gene")
    for run in extra:
        run[0]["fresh_fitness"] = "never"
    pooled = defaultdict(list)
    for k, r, g in allruns + extra:
        if k["fresh_fitness"] == "never":
            pooled[(k["scope"], k["universal"], int(k["t_repr"]))].append((k, r, g))
    for key in sorted(pooled):
        print(cell_line(f"{key[0]}, {key[1]}, {key[2]}", summary(pooled[key])))
    print()
    print("### Each factor on its own (pooled over the others, the paper's fitness rule)")
    print()
    print("| factor | level | runs | sensor-guided gate passing | median collisions | gate passings / 100 cycles |")
    print("|---|---|---|---|---|---|")
    paper_rule = [x for x in allruns if x[0]["fresh_fitness"] == "never"]
    for factor in ["universal", "scope", "t_repr", "mode"]:
        levels = sorted({x[0][factor] for x in paper_rule})
        for lv in levels:
            s = summary([x for x in paper_rule if x[0][factor] == lv])
            print(f"| {factor} | {lv} | {s['n']} | {pct(s['guided'], s['guided_n'])} | "
                  f"{s['coll']:.1f} | {s['gate']:.3f} |")
    print()
    print("### Beyond the paper: fresh_fitness, pooled over translators and GPMs (40 runs per row)")
    print()
    print("| reading | t_repr | fresh_fitness | runs | sensor-guided gate passing | median collisions | gate passings / 100 cycles |")
    print("|---|---|---|---|---|---|---|")
    ff = defaultdict(list)
    for x in allruns:
        k = x[0]
        ff[(k["scope"], int(k["t_repr"]), k["fresh_fitness"])].append(x)
    for key in sorted(ff, key=lambda k: (k[0], k[1], ["never", "child", "change"].index(k[2]))):
        s = summary(ff[key])
        print(f"| {key[0]} | {key[1]} | {key[2]} | {s['n']} | {pct(s['guided'], s['guided_n'])} | "
              f"{s['coll']:.1f} | {s['gate']:.3f} |")
    print()


def benchmarks():
    print("### Erosion (30 wall followers) and invasion (1 wall follower, 29 paper starts), 5 seeds per cell")
    print()
    print("| reading, translator, t_repr, GPM, fresh_fitness | erosion: median gate passings / 100 cycles in 50k–150k | erosion: runs ≥ 2.0 | erosion: median collisions in 50k–150k | invasion: runs ≥ 50 % sensing at cycle 2,000 | invasion: median gate passings in 50k–150k |")
    print("|---|---|---|---|---|---|")
    cells = defaultdict(lambda: {"erosion": [], "invasion": []})
    for bench in ["erosion", "invasion"]:
        for reading in ["byte", "gene"]:
            for r in rows(f"{bench}-{reading}-trajectory.csv"):
                k = keyed(r["point"])
                key = (reading, k["universal"], int(k["t_repr"]), k["mode"], k["fresh_fitness"])
                cells[key][bench].append(r)
    for key in sorted(cells):
        e, i = cells[key]["erosion"], cells[key]["invasion"]
        eg = [float(r["gate_50000_150000"]) for r in e]
        ec = [float(r["collisions_50000_150000"]) for r in e]
        inv = sum(float(r["sensing_at_2000"]) >= 0.5 for r in i)
        ig = [float(r["gate_50000_150000"]) for r in i]
        print(f"| {', '.join(map(str, key))} | {median(eg):.2f} | {sum(g >= 2.0 for g in eg)} of {len(eg)} | "
              f"{median(ec):.1f} | {inv} of {len(i)} | {median(ig):.2f} |")
    print()


def done_when():
    rs = runs_of("done-when")
    if not rs:
        return
    table("The check of the issue: 10 fixed + 10 flexible runs with the defaults", "GPM")
    for mode in ["fixed", "flexible"]:
        print(cell_line(mode, summary([x for x in rs if x[1]["mode"] == mode])))
    print(cell_line("both", summary(rs)))
    print()
    # The binary's criterion against guided.py's, run by run, and the runs against the
    # factorial's cell with the same settings (gene, triples, 400, never), by checksum.
    agree = sum((r["sensor_guided_gate_passing"] == "true") == (g["sensor_guided_gate_passing"] == "True")
                for _, r, g in rs)
    cell = {(r["mode"], r["seed"]): r["checksum"] for k, r, _ in runs_of("factorial-gene", "gene")
            if (k["universal"], k["t_repr"], k["fresh_fitness"]) == ("triples", "400", "never")}
    same = sum(cell.get((r["mode"], r["seed"])) == r["checksum"] for _, r, _ in rs)
    print(f"evoswarm and guided.py agree on {agree} of {len(rs)} runs; {same} of {len(rs)} checksums "
          f"equal the factorial cell's.")
    print()


def presets():
    paper = runs_of("paper")
    if paper:
        table("The paper's three blocks with the defaults (6 seeds per setting)", "block")
        for b in ["flexible", "fixed", "mold"]:
            sel = [x for x in paper if x[1]["block"] == b]
            if sel:
                s = summary(sel)
                print(cell_line(b, s))
        sel = [x for x in paper if x[1]["block"] in ("flexible", "fixed")]
        s = summary(sel)
        print(cell_line("M (flexible and fixed)", s))
        print()
        group = sum(r["gate_passing_group"] == "true" for _, r, _ in sel)
        print(f"Runs with M in the paper's gate-passing groups (> 0.8 passings per 100 cycles over the "
              f"whole run): {pct(group, len(sel))} of {len(sel)} (paper: 45 %).")
        print()
        fixed = sorted((x for x in paper if x[1]["block"] == "fixed"), key=lambda x: int(x[1]["seed"]))
        ok = [g["sensor_guided_gate_passing"] == "True" for _, _, g in fixed]
        blocks = [sum(ok[i:i + 30]) for i in range(0, len(ok), 30)]
        print(f"Fixed GPM, sensor-guided runs by blocks of 30 seeds: {blocks} "
              f"(seeds 1-10: {sum(ok[:10])} of 10).")
        print()
    q = runs_of("question")
    if q:
        table("The open question with the defaults: flexible (0.42‰–1.15‰) against fixed", "block")
        flex = [x for x in q if x[1]["block"].startswith("flexible")]
        fixed = [x for x in q if x[1]["block"] == "fixed"]
        print(cell_line("flexible, 18 settings", summary(flex)))
        print(cell_line("fixed", summary(fixed)))
        print()


def variants():
    rs = runs_of("variants")
    if not rs:
        return
    table("Beyond the paper on top of the defaults: memory genome and recombination (seeds 1-30 per GPM)",
          "memory, recombination")
    cells = defaultdict(list)
    for x in rs:
        cells[(x[0]["memory"], x[0]["recombination"])].append(x)
    for key in sorted(cells):
        print(cell_line(f"{key[0]}, {key[1]}", summary(cells[key])))
    print()


def main():
    factorial()
    benchmarks()
    done_when()
    presets()
    variants()


if __name__ == "__main__":
    main()
