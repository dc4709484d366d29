"""Runs launch_scripts/swarm.launch.py without a ROS 2 installation.

The `launch` and `launch_ros` modules are replaced by stand-ins that record what the launch file
asks for; the script then checks the actions (an arena Node in /arena, one robot Node per robot in
/robot_<i>, respawned, every node with the parameters file and the `robots` override, a shutdown
when the arena exits) and turns each Node into the command line that launch_ros gives it:

    EXECUTABLE ARGUMENTS --ros-args -r __node:=NAME -r __ns:=NAMESPACE
        --params-file FILE --params-file TMP.yaml       (a dict parameter: a file of /** keys)

and runs the swarm from exactly those command lines, checking that the arena finishes the run
with every robot. Run it inside a network namespace whose loopback has multicast (the Rust test
`distributed::the_ros2_launch_file_runs_a_swarm` does).

    python3 tests/interop/launch_file.py --bin-dir target/release --out /tmp/x --domain 43
"""

import argparse
import importlib.util
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import types

ROOT = pathlib.Path(__file__).resolve().parents[2]


class Action:
    """A launch action: its keyword arguments, as given."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


def stand_ins(config):
    """Modules `launch…` and `launch_ros.actions` with recording stand-ins."""
    made = {}

    def module(name, **attrs):
        m = types.ModuleType(name)
        m.__dict__.update(attrs)
        made[name] = m
        return m

    class LaunchConfiguration:
        def __init__(self, name):
            self.name = name

        def perform(self, context):
            return context[self.name]

    kinds = {k: type(k, (Action,), {}) for k in [
        "LaunchDescription", "DeclareLaunchArgument", "EmitEvent", "OpaqueFunction",
        "RegisterEventHandler", "OnProcessExit", "Shutdown", "Node"]}
    module("launch", LaunchDescription=kinds["LaunchDescription"])
    module("launch.actions", **{k: kinds[k] for k in [
        "DeclareLaunchArgument", "EmitEvent", "OpaqueFunction", "RegisterEventHandler"]})
    module("launch.event_handlers", OnProcessExit=kinds["OnProcessExit"])
    module("launch.events", Shutdown=kinds["Shutdown"])
    module("launch.substitutions", LaunchConfiguration=LaunchConfiguration)
    module("launch_ros")
    module("launch_ros.actions", Node=kinds["Node"])
    return made, kinds


def command(node, tmp):
    """The command line launch_ros builds for a Node (launch_ros/actions/node.py)."""
    k = node.kwargs
    cmd = [k["executable"], *k.get("arguments", []), "--ros-args"]
    if "name" in k:
        cmd += ["-r", f"__node:={k['name']}"]
    if "namespace" in k:
        cmd += ["-r", f"__ns:={k['namespace']}"]
    for p in k.get("parameters", []):
        if isinstance(p, dict):
            f = tempfile.NamedTemporaryFile("w", suffix=".yaml", dir=tmp, delete=False)
            json.dump({"/**": {"ros__parameters": p}}, f)  # JSON is YAML
            f.close()
            p = f.name
        cmd += ["--params-file", p]
    return cmd


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin-dir", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--robots", type=int, default=3)
    a = ap.parse_args()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    made, kinds = stand_ins(None)
    sys.modules.update(made)
    spec = importlib.util.spec_from_file_location("swarm_launch", ROOT / "launch_scripts" / "swarm.launch.py")
    launch_file = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(launch_file)

    def check(ok, what):
        if not ok:
            sys.exit(f"launch_file: FAILED: {what}")

    ld = launch_file.generate_launch_description()
    declared = {d.args[0]: d.kwargs["default_value"] for d in ld.args[0]
                if isinstance(d, kinds["DeclareLaunchArgument"])}
    check(set(declared) == {"robots", "bin_dir", "params_file", "out"}, f"arguments {declared}")
    opaque = [x for x in ld.args[0] if isinstance(x, kinds["OpaqueFunction"])]
    check(len(opaque) == 1, "one OpaqueFunction")
    # The run: a short one, from a parameters file of the shipped one's keys.
    params = out / "params.yaml"
    shipped = (ROOT / "launch_scripts" / "params.yaml").read_text()
    params.write_text(shipped.replace("cycles: 300000", "cycles: 300"))
    context = {"robots": str(a.robots), "bin_dir": a.bin_dir, "params_file": str(params),
               "out": str(out / "run")}
    actions = opaque[0].kwargs["function"](context)
    nodes = [x for x in actions if isinstance(x, kinds["Node"])]
    arena = [x for x in nodes if x.kwargs["name"] == "arena_node"]
    robots = [x for x in nodes if x.kwargs["name"] == "robot_node"]
    check(len(arena) == 1 and arena[0].kwargs["namespace"] == "/arena", "the arena Node in /arena")
    check([r.kwargs["namespace"] for r in robots] == [f"/robot_{i}" for i in range(a.robots)],
          f"robot namespaces {[r.kwargs['namespace'] for r in robots]}")
    check(all(r.kwargs.get("respawn") is True for r in robots), "robots respawn")
    check(all(x.kwargs["parameters"] == [str(params), {"robots": a.robots}] for x in nodes),
          "every node gets the parameters file and the robots override")
    ends = [x for x in actions if isinstance(x, kinds["RegisterEventHandler"])]
    check(len(ends) == 1 and ends[0].args[0].kwargs["target_action"] is arena[0],
          "a shutdown when the arena exits")

    env = dict(os.environ, ROS_DOMAIN_ID=str(a.domain))
    tmp = tempfile.mkdtemp(dir=out)
    procs = []
    for i, r in enumerate(robots):
        procs.append(subprocess.Popen(command(r, tmp), env=env,
                                      stderr=open(out / f"robot_{i}.log", "w")))
    arena_cmd = command(arena[0], tmp)
    (out / "arena.cmd").write_text(" ".join(arena_cmd))
    arena_log = out / "arena.log"
    code = subprocess.run(arena_cmd, env=env, stderr=open(arena_log, "w"), timeout=120).returncode
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
    check(code == 0, f"arena exit {code}:\n{arena_log.read_text()}")
    summary = json.loads((out / "run" / "summary.json").read_text())
    check(summary["cycles"] == 300 and summary["robots"] == a.robots, f"summary {summary['cycles']}")
    check("missing_robots" not in summary["execution"], f"missing: {summary['execution']}")
    check(all(p.returncode == 0 for p in procs), f"robot exits {[p.returncode for p in procs]}")
    print(f"launch_file: ok: {len(nodes)} Nodes; the swarm ran {summary['cycles']} cycles from "
          f"their command lines (the arena's: {' '.join(arena_cmd)})")


if __name__ == "__main__":
    main()
