"""Interop with an independent DDS implementation: Eclipse Cyclone DDS (Python binding).

Starts an arena_node for 2 robots and a robot_node for robot 0, and plays robot 1 itself:
it decodes robot 0's perception, operation, status and genome offers with types built from
msgs/msg/*.msg (and the standard geometry_msgs/PoseArray), answers every perception of
robot 1 with an operation (Move 4 mm), and checks that the arena accepted them (robot 1
moved, nobody is missing). This is what `ros2 topic echo` on a ROS 2 machine does with these
topics. Run it inside a network namespace whose loopback has multicast (the Rust test
`distributed::cyclone_dds_reads_and_writes_the_swarm_topics` does).

With `--link local` both robots are robot_nodes on the same-host link (`distributed.link =
"local"`), and Cyclone only watches: robot 0's perceptions and operations every
`viz_interval` cycles, its statuses and offers, the poses and markers, as a tool would.

    python3 tests/interop/cyclone_interop.py --bin-dir target/release --out /tmp/x --domain 25
"""

import argparse
import json
import math
import os
import pathlib
import subprocess
import sys
import time

os.environ.setdefault(
    "CYCLONEDDS_URI",
    "<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
    "<AllowMulticast>true</AllowMulticast></General></Domain></CycloneDDS>",
)

try:
    from cyclonedds.core import Qos, Policy
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.idl import make_idl_struct
    import cyclonedds.idl.types as t
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration
except ImportError as e:
    sys.exit(f"cyclone_interop: {e}: install it with `pip install -r tests/interop/requirements.txt`")

MSG_DIR = pathlib.Path(__file__).resolve().parents[2] / "msgs" / "msg"
PRIMITIVES = {
    "bool": bool, "uint8": t.uint8, "int8": t.int8, "int16": t.int16, "uint16": t.uint16,
    "int32": t.int32, "uint32": t.uint32, "int64": t.int64, "uint64": t.uint64,
    "float32": t.float32, "float64": t.float64, "string": str,
}


def struct(pkg, name, fields):
    return make_idl_struct(f"{name}_", f"{pkg}::msg::dds_::{name}_", fields)


# The standard types the others are made of, each defined once.
TIME = struct("builtin_interfaces", "Time", {"sec": t.int32, "nanosec": t.uint32})
HEADER = struct("std_msgs", "Header", {"stamp": TIME, "frame_id": str})
POINT = struct("geometry_msgs", "Point", {"x": t.float64, "y": t.float64, "z": t.float64})
VECTOR3 = struct("geometry_msgs", "Vector3", {"x": t.float64, "y": t.float64, "z": t.float64})
QUATERNION = struct("geometry_msgs", "Quaternion",
                    {"x": t.float64, "y": t.float64, "z": t.float64, "w": t.float64})
POSE = struct("geometry_msgs", "Pose", {"position": POINT, "orientation": QUATERNION})
KNOWN = {"builtin_interfaces/Time": TIME, "std_msgs/Header": HEADER}


def field_type(ros):
    base, _, rest = ros.partition("[")
    inner = PRIMITIVES.get(base) or KNOWN[base]
    if not rest:
        return inner
    size = rest.rstrip("]")
    return t.array[inner, int(size)] if size else t.sequence[inner]


def msg_type(name):
    """The IDL type of msgs/msg/<name>.msg, read from the file."""
    fields = {}
    for line in (MSG_DIR / f"{name}.msg").read_text().splitlines():
        line = line.split("#")[0].strip()
        if not line or "=" in line:
            continue
        ros, field = line.split()[:2]
        fields[field] = field_type(ros)
    return struct("evoswarm_msgs", name, fields)


def markers():
    """visualization_msgs/MarkerArray, ROS 2 Jazzy layout."""
    point, vec, pose, header = POINT, VECTOR3, POSE, HEADER
    color = struct("std_msgs", "ColorRGBA", {"r": t.float32, "g": t.float32, "b": t.float32, "a": t.float32})
    dur = struct("builtin_interfaces", "Duration", {"sec": t.int32, "nanosec": t.uint32})
    image = struct("sensor_msgs", "CompressedImage",
                   {"header": header, "format": str, "data": t.sequence[t.uint8]})
    uv = struct("visualization_msgs", "UVCoordinate", {"u": t.float32, "v": t.float32})
    mesh = struct("visualization_msgs", "MeshFile", {"filename": str, "data": t.sequence[t.uint8]})
    marker = struct("visualization_msgs", "Marker", {
        "header": header, "ns": str, "id": t.int32, "type": t.int32, "action": t.int32,
        "pose": pose, "scale": vec, "color": color, "lifetime": dur, "frame_locked": bool,
        "points": t.sequence[point], "colors": t.sequence[color], "texture_resource": str,
        "texture": image, "uv_coordinates": t.sequence[uv], "text": str, "mesh_resource": str,
        "mesh_file": mesh, "mesh_use_embedded_materials": bool})
    return struct("visualization_msgs", "MarkerArray", {"markers": t.sequence[marker]})


def geometry():
    return struct("geometry_msgs", "PoseArray", {"header": HEADER, "poses": t.sequence[POSE]})


def frames_and_diagnostics():
    """tf2_msgs/TFMessage, diagnostic_msgs/DiagnosticArray and rosgraph_msgs/Clock."""
    header = HEADER
    transform = struct("geometry_msgs", "Transform",
                       {"translation": VECTOR3, "rotation": QUATERNION})
    stamped = struct("geometry_msgs", "TransformStamped",
                     {"header": header, "child_frame_id": str, "transform": transform})
    tf = struct("tf2_msgs", "TFMessage", {"transforms": t.sequence[stamped]})
    kv = struct("diagnostic_msgs", "KeyValue", {"key": str, "value": str})
    status = struct("diagnostic_msgs", "DiagnosticStatus", {
        "level": t.uint8, "name": str, "message": str, "hardware_id": str,
        "values": t.sequence[kv]})
    diag = struct("diagnostic_msgs", "DiagnosticArray",
                  {"header": header, "status": t.sequence[status]})
    clock = struct("rosgraph_msgs", "Clock", {"clock": TIME})
    return tf, diag, clock


def valid(samples):
    """Data samples only (Cyclone also returns instance state changes as InvalidSample)."""
    return [x for x in samples if type(x).__name__ != "InvalidSample"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin-dir", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--link", choices=["dds", "local"], default="dds")
    ap.add_argument("--offers", choices=["relayed", "shared"], default="relayed")
    a = ap.parse_args()
    watch = a.link == "local"
    cycles, interval, viz = 300, 100, 10
    common = ["--seed", "5", "--set", "robots=2", "--set", f"cycles={cycles}",
              "--set", f"record.interval={interval}", "--set", "distributed.offer_timeout_s=0.3",
              "--set", f"distributed.viz_interval={viz}", "--set", f"distributed.link={a.link}",
              "--set", f"distributed.offers={a.offers}",
              # Epochs at cycles 100, 200 and 300 (the default period, 400, has none in 300 cycles).
              "--set", "brain.t_repr=100",
              "--domain-id", str(a.domain)]
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    robots = [subprocess.Popen([f"{a.bin_dir}/robot_node", "--robot", str(i), *common],
                               stderr=open(out / f"robot_{i}.log", "w"))
              for i in ([0, 1] if watch else [0])]
    arena = subprocess.Popen([f"{a.bin_dir}/arena_node", "--out", str(out / "run"), "--quiet", *common],
                             stderr=open(out / "arena.log", "w"))

    Perception, Operation = msg_type("Perception"), msg_type("Operation")
    GenomeOffer, RobotStatus = msg_type("GenomeOffer"), msg_type("RobotStatus")
    PoseArray = geometry()
    TFMessage, DiagnosticArray, Clock = frames_and_diagnostics()
    # Perception and operation are best effort (the lockstep protocol re-sends), the rest
    # reliable: docs/PROTOCOL.md.
    xcdr1 = Policy.DataRepresentation(use_cdrv0_representation=True)
    qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(256), xcdr1)
    lossy = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(64), xcdr1)
    dp = DomainParticipant(a.domain)

    def reader(name, ty, q=qos):
        return DataReader(dp, Topic(dp, f"rt/{name}", ty, qos=q), qos=q)

    def writer(name, ty, q=qos):
        return DataWriter(dp, Topic(dp, f"rt/{name}", ty, qos=q), qos=q)

    # The genome offers are transient local (a restarted robot hears the offers of the epoch
    # it rejoins in): a volatile writer would not match the robots' readers. One topic for the
    # reader and the writer (Cyclone refuses a second with other QoS).
    durable = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(64),
                  Policy.Durability.TransientLocal, xcdr1)
    offers_topic = Topic(dp, "rt/genome_offers", GenomeOffer, qos=durable)
    seen = {k: [] for k in ["perception", "operation", "status", "offers", "poses", "markers",
                            "tf", "diagnostics", "clock"]}
    readers = {
        "perception": reader("robot_0/perception", Perception, lossy),
        "operation": reader("robot_0/operation", Operation, lossy),
        "status": reader("robot_0/status", RobotStatus),
        "offers": DataReader(dp, offers_topic, qos=durable),
        "poses": reader("arena/poses", PoseArray),
        "markers": reader("arena/markers", markers()),
        "tf": reader("tf", TFMessage),
        "diagnostics": reader("diagnostics", DiagnosticArray),
        # rclcpp's clock QoS: best effort, keep last 1.
        "clock": reader("clock", Clock, lossy),
    }
    # Relayed offers: what the arena passes on to robot 1 (played here), robot 0's offers.
    relayed = DataReader(dp, Topic(dp, "rt/robot_1/offers", GenomeOffer, qos=durable), qos=durable)
    heard = []
    my_perception = reader("robot_1/perception", Perception, lossy)
    my_operation = writer("robot_1/operation", Operation, lossy)
    my_status = writer("robot_1/status", RobotStatus)
    # Malformed input the arena must count and drop: an unknown command, and bytes that do not
    # decode as an Operation at all (same topic and type name, another layout).
    Garbage = struct("evoswarm_msgs", "Operation", {"x": t.uint8})
    garbage = writer("robot_1/operation", Garbage, lossy)
    offers_out = DataWriter(dp, offers_topic, qos=durable)

    def status(cycle):
        return RobotStatus(
            robot=1, cycle=cycle, fitness=0.0, fitness_sum=0.0, books=[0.0] * 6,
            books_sum=[0.0] * 6, states=0, transitions=0,
            translator_states=0, state=-1, senses=False, behaviour_mutations=0, behaviour_changes=0,
            translator_mutations=0, translator_changes=0, translator_undone=0,
            translator_unstable=0, translator_decodings=0, adoptions=0, recombinations=0,
            memory_restores=0, cycles_stood_still=0, dropped_messages=0, offers_missed=0, offers_heard=0,
            restarts=0, handshake=(cycle == 0), peers=1,
            behaviour_gene=[], translator_gene=[], behaviour="", translator="",
            adopted_cycle=0, adopted_from=0)

    answered, started, forged, deadline = 0, False, 0, time.time() + 60
    while watch and arena.poll() is None and time.time() < deadline:
        for k, r in readers.items():
            seen[k].extend(valid(r.take(N=256)))
        time.sleep(0.002)
    while not watch and arena.poll() is None and time.time() < deadline:
        if not started:
            my_status.write(status(0))
        for p in valid(my_perception.take(N=64)):
            if p.cycle == 0:
                continue
            if p.cycle == 1 and not started:
                my_operation.write(Operation(robot=1, cycle=1, command=77, parameter=0, additional=0,
                                               offered=False))
                garbage.write(Garbage(x=1))
            started = True
            if p.cycle == 100:
                # An offer robot 0 must count and drop: its translator does not parse.
                offers_out.write(GenomeOffer(robot=1, cycle=100, fitness=1e9, behaviour_gene=[],
                                             translator_gene=[], translator="state ?? garbage",
                                             behaviour=""))
            if p.cycle == 150 and not forged:
                # Issue 13: well-formed forgeries (robot 0's own genome of cycle 100) that robot 0
                # must refuse as implausible: a fitness no robot can reach, and an offer for an
                # epoch to come (robot 0 takes offers at cycle 200, half a period ahead at most).
                own = [o for o in seen["offers"] if o.robot == 0 and o.cycle == 100]
                for cycle, fitness in ([(200, 1e9), (300, 100.0)] if own else []):
                    o = own[0]
                    offers_out.write(GenomeOffer(robot=1, cycle=cycle, fitness=fitness,
                                                 behaviour_gene=o.behaviour_gene,
                                                 translator_gene=o.translator_gene,
                                                 translator=o.translator, behaviour=o.behaviour))
                    forged += 1
            if p.cycle % interval == 0 or p.cycle == cycles:
                my_status.write(status(p.cycle))
            my_operation.write(Operation(robot=1, cycle=p.cycle, command=0, parameter=4, additional=0,
                                           offered=False))
            answered = max(answered, p.cycle)
        for k, r in readers.items():
            seen[k].extend(valid(r.take(N=256)))
        heard.extend(valid(relayed.take(N=64)))
        time.sleep(0.002 if started else 0.2)
    for k, r in readers.items():
        seen[k].extend(valid(r.take(N=256)))
    arena.wait(timeout=30)
    for r in robots:
        r.wait(timeout=30)

    def check(ok, what):
        if not ok:
            sys.exit(f"cyclone_interop: FAILED: {what}\narena log:\n{(out / 'arena.log').read_text()}")

    check(arena.returncode == 0, f"arena exit {arena.returncode}")
    check(watch or answered == cycles, f"robot 1 answered up to cycle {answered} of {cycles}")
    # (A perception may come twice: the arena re-sends it while robot 0 waits for the offer
    # robot 1 never makes.) On the local link the topics carry every viz-th cycle.
    published = list(range(viz if watch else 1, cycles + 1, viz if watch else 1))
    pc = sorted({p.cycle for p in seen["perception"] if p.cycle > 0})
    check(pc == published, f"perceptions of robot 0: {pc[:5]}…{pc[-5:]}")
    check(all(len(p.ir) == 7 for p in seen["perception"]), "7 IR values")
    check(all(p.header.frame_id == "robot_0/base_link" for p in seen["perception"] if p.cycle > 0),
          "perceptions in robot 0's body frame")
    stamps = [p.header.stamp.sec * 10**9 + p.header.stamp.nanosec for p in seen["perception"]
              if p.cycle > 0]
    check(stamps and stamps[-1] == cycles * 11_000_000, f"perception stamps {stamps[-1:]}")
    check(any(p.neighbours == [1] for p in seen["perception"]), "neighbour ids on epochs")
    ops = seen["operation"]
    check(sorted({o.cycle for o in ops}) == published
          and all(o.robot == 0 and o.command <= 4 for o in ops),
          f"operations of robot 0: {len(ops)}")
    offers = [o for o in seen["offers"] if o.robot == 0]
    check([o.cycle for o in offers] == [100, 200, 300], f"genome offers: {[o.cycle for o in offers]}")
    check(all(o.translator.strip() and len(o.translator_gene) > 100 for o in offers),
          "offers carry the translator and its gene")
    st = sorted({s.cycle for s in seen["status"]} - {0})
    check(st == [100, 200, 300], f"status cycles {st}")
    last = [s for s in seen["status"] if s.cycle == cycles][-1]
    check(last.robot == 0 and len(last.translator_gene) > 100 and last.translator.strip(),
          "status carries the genome")
    # `senses` decodes in place: an automaton whose transitions name no sensor cannot sense.
    # (Seed 5: robot 0's automaton at cycle 100 is still sensor-free, so the check is not empty.)
    blind = [s for s in seen["status"] if s.cycle > 0
             and not any(" h" in l for l in s.behaviour.splitlines() if "->" in l)]
    check(blind and all(s.senses is False for s in blind),
          f"sensor-free automata report senses = false: {[(s.cycle, s.senses) for s in blind]}")
    check(watch or forged == 2, f"{forged} forged offers sent (robot 0's offer 100 not seen?)")
    # Shared offers: robot 0 hears the forged offers and drops them; relayed, the arena does
    # (they never reach robot 0), and passes robot 0's offers on to robot 1, played here.
    shared = a.offers == "shared"
    check(watch or last.adoptions == 0, f"robot 0 adopted {last.adoptions} times")
    check(watch or not shared or last.dropped_messages >= 3,
          f"robot 0 did not drop the malformed and the two implausible offers: dropped "
          f"{last.dropped_messages}")
    dropper = "robot_0.log" if shared else "arena.log"
    log = (out / dropper).read_text()
    check(watch or ("claims fitness 1000000000" in log and "is for cycle 300" in log),
          f"{dropper} does not name the implausible offers:\n{log}")
    passed_on = sorted({o.cycle for o in heard if o.robot == 0})
    check(watch or shared or passed_on == [100, 200, 300],
          f"offers passed on to robot 1: {passed_on}")
    poses = seen["poses"]
    check(len(poses) >= 20 and all(len(p.poses) == 2 for p in poses), f"{len(poses)} pose arrays")
    p0, p1 = poses[0].poses[1].position, poses[-1].poses[1].position
    moved = math.hypot(p1.x - p0.x, p1.y - p0.y)
    check(watch or moved > 0.002, f"robot 1 (played here) moved {moved * 1000:.1f} mm: the arena took its operations")
    mk = seen["markers"]
    check(len(mk) >= 20, f"{len(mk)} marker arrays")
    kinds = sorted((m.ns, m.id, m.type) for m in mk[-1].markers)
    check(kinds == [("headings", 0, 0), ("headings", 1, 0), ("robots", 0, 3), ("robots", 1, 3),
                    ("wall", 0, 1), ("wall", 1, 1)], f"markers {kinds}")
    tf = seen["tf"]
    check(len(tf) >= 20, f"{len(tf)} TF messages")
    frames = sorted((x.header.frame_id, x.child_frame_id) for x in tf[-1].transforms)
    check(frames == [("arena", "robot_0/base_link"), ("arena", "robot_1/base_link")],
          f"TF frames {frames}")
    r = tf[-1].transforms[0].transform.rotation
    check(abs(r.x * r.x + r.y * r.y + r.z * r.z + r.w * r.w - 1) < 1e-9, f"rotation {r}")
    diag = [d for d in seen["diagnostics"] if d.status]
    check(len(diag) >= 3, f"{len(diag)} diagnostics")
    values = {v.key: v.value for v in diag[-1].status[0].values}
    check(diag[-1].status[0].name == "evoswarm: arena" and values.get("cycle") == str(cycles)
          and values.get("missing robots") == "[]", f"diagnostics {diag[-1].status[0]}")
    check(watch or int(values["dropped messages"]) >= 2,
          f"the arena's diagnostics do not count the malformed operations: {values}")
    clocks = [c.clock.sec * 10**9 + c.clock.nanosec for c in seen["clock"]]
    check(len(clocks) >= 100 and clocks == sorted(clocks), f"{len(clocks)} /clock samples")
    summary = json.loads((out / "run" / "summary.json").read_text())
    check("missing_robots" not in summary["execution"], f"missing: {summary['execution']}")
    check(watch or summary["execution"].get("dropped_messages", 0) >= 2,
          f"the malformed operations were not counted: {summary['execution']}")
    print(f"cyclone_interop: ok ({a.link} link): {len(pc)} perceptions, {len(ops)} operations, {len(offers)} offers, "
          f"{len(st)} statuses, {len(poses)} pose arrays, {len(mk)} marker arrays, {len(tf)} TF "
          f"messages, {len(diag)} diagnostics, {len(clocks)} clocks decoded; "
          f"robot 1 moved {moved * 1000:.0f} mm; {summary['execution'].get('dropped_messages', 0)} "
          "malformed operations dropped by the arena")


if __name__ == "__main__":
    main()
