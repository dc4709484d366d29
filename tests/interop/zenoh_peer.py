"""Interop with an independent Zenoh peer: Eclipse Zenoh's Python binding (PyPI eclipse-zenoh),
on a swarm whose nodes speak Zenoh as ROS 2's rmw_zenoh does (distributed.middleware = "zenoh").

Starts `evoswarm router`, an arena_node and two robot_nodes, and, as a ROS 2 tool on rmw_zenoh
would, finds the swarm's entities from their liveliness tokens (@ros2_lv/<domain>/...), checks
each token's type hash against one computed here from msgs/msg/*.msg with rosidl's own
algorithm (REP 2011: SHA-256 of the type description as json.dumps writes it), subscribes to
robot 0's topics, decodes their CDR with types built from the .msg files (cyclone_interop's), and
reads rmw_zenoh's attachment (sequence number, source timestamp, gid). Then it publishes
malformed samples on robot 1's operation key, which the arena must count and drop: the Rust
test (`distributed::zenoh`) checks that the run is still the embedded run.

    python3 tests/interop/zenoh_peer.py --bin-dir target/release --evoswarm target/release/evoswarm \
        --out /tmp/x --domain 61
"""

import argparse
import hashlib
import json
import pathlib
import struct as bytes_struct
import subprocess
import sys
import threading
import time

try:
    import zenoh
except ImportError as e:
    sys.exit(f"zenoh_peer: {e}: install it with `pip install -r tests/interop/requirements.txt`")

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from cyclone_interop import msg_type, MSG_DIR  # noqa: E402  (the CDR types from the .msg files)

ROUTER = "tcp/127.0.0.1:7447"

# type_description_interfaces/FieldType ids (rosidl_generator_type_description).
IDS = {"int8": 2, "uint8": 3, "char": 3, "int16": 4, "uint16": 5, "int32": 6, "uint32": 7,
       "int64": 8, "uint64": 9, "float32": 10, "float64": 11, "bool": 15, "byte": 16, "string": 17}
STANDARD = {
    "std_msgs/msg/Header": "builtin_interfaces/Time stamp\nstring frame_id",
    "builtin_interfaces/msg/Time": "int32 sec\nuint32 nanosec",
}


def definition(full):
    pkg, _, name = full.split("/")
    if pkg == "evoswarm_msgs":
        return (MSG_DIR / f"{name}.msg").read_text()
    return STANDARD[full]


def fields(text):
    out = []
    for line in text.splitlines():
        line = line.split("#")[0].strip()
        if not line or "=" in line:
            continue
        ros, name = line.split()[:2]
        base, _, arr = ros.partition("[")
        if base in IDS:
            tid, nested = IDS[base], ""
        else:
            p, n = base.split("/")
            tid, nested = 1, f"{p}/msg/{n}"
        cap = 0
        if arr:
            size = arr.rstrip("]")
            if size:
                tid, cap = tid + 48, int(size)
            else:
                tid += 144
        out.append({"name": name, "type": {"type_id": tid, "capacity": cap,
                                           "string_capacity": 0, "nested_type_name": nested}})
    return out


def rihs01(full):
    """The REP 2011 type hash, as rosidl_generator_type_description.calculate_type_hash."""
    own = fields(definition(full))
    refs, todo = {}, [f["type"]["nested_type_name"] for f in own]
    while todo:
        t = todo.pop()
        if t and t not in refs:
            refs[t] = fields(definition(t))
            todo += [f["type"]["nested_type_name"] for f in refs[t]]
    doc = {"type_description": {"type_name": full, "fields": own},
           "referenced_type_descriptions": [{"type_name": n, "fields": refs[n]} for n in sorted(refs)]}
    text = json.dumps(doc, ensure_ascii=True, separators=(", ", ": "), sort_keys=False)
    return "RIHS01_" + hashlib.sha256(text.encode()).hexdigest()


def attachment(a):
    """rmw_zenoh's attachment: i64 sequence, i64 timestamp, then the 16-byte gid as a sequence."""
    assert a is not None and len(a) == 33, f"attachment of {None if a is None else len(a)} bytes"
    seq, stamp = bytes_struct.unpack_from("<qq", a)
    assert a[16] == 16, f"gid length {a[16]}"
    return seq, stamp, bytes(a[17:])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin-dir", required=True)
    ap.add_argument("--evoswarm", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--cycles", type=int, default=3000)
    a = ap.parse_args()
    d = a.domain
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    common = ["--seed", "5", "--set", "robots=2", "--set", f"cycles={a.cycles}",
              "--set", "record.interval=100", "--set", "brain.t_repr=100",
              "--set", "distributed.middleware=zenoh", "--domain-id", str(d)]
    router = subprocess.Popen([a.evoswarm, "router", "--listen", ROUTER],
                              stderr=open(out / "router.log", "w"))
    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([ROUTER]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    for _ in range(100):
        try:
            session = zenoh.open(conf)
            break
        except Exception:  # the router is not listening yet
            time.sleep(0.1)
    else:
        sys.exit("zenoh_peer: no router at " + ROUTER)

    seen = {k: [] for k in ["perception", "operation", "status", "genome_offers", "offers", "clock"]}
    lock = threading.Lock()

    def keep(kind):
        def cb(sample):
            att = sample.attachment.to_bytes() if sample.attachment is not None else None
            with lock:
                seen[kind].append((str(sample.key_expr), sample.payload.to_bytes(), att))
        return cb

    subs = [session.declare_subscriber(f"{d}/robot_0/perception/**", keep("perception")),
            session.declare_subscriber(f"{d}/robot_0/operation/**", keep("operation")),
            session.declare_subscriber(f"{d}/robot_0/status/**", keep("status")),
            session.declare_subscriber(f"{d}/genome_offers/**", keep("genome_offers")),
            session.declare_subscriber(f"{d}/robot_1/offers/**", keep("offers")),
            session.declare_subscriber(f"{d}/clock/**", keep("clock"))]
    robots = [subprocess.Popen([f"{a.bin_dir}/robot_node", "--robot", str(i), *common],
                               stderr=open(out / f"robot_{i}.log", "w")) for i in (0, 1)]
    arena = subprocess.Popen([f"{a.bin_dir}/arena_node", "--out", str(out / "run"), "--quiet", *common],
                             stderr=open(out / "arena.log", "w"))

    # The graph, as rmw_zenoh's graph cache reads it: every entity's liveliness token.
    tokens = []
    deadline = time.time() + 30
    while time.time() < deadline:
        tokens = [str(r.ok.key_expr) for r in session.liveliness().get(f"@ros2_lv/{d}/**") if r.ok]
        ops = [t for t in tokens if "/MS/" in t and "/%robot_1%operation/" in t]
        if ops and len([t for t in tokens if "/NN/" in t]) >= 3:
            break
        time.sleep(0.1)
    nodes = sorted("/".join(t.split("/")[7:9]) for t in tokens if "/NN/" in t)
    assert nodes == ["%arena/arena_node", "%robot_0/robot_node", "%robot_1/robot_node"], nodes
    checked = 0
    for t in tokens:
        parts = t.split("/")
        if parts[5] not in ("MP", "MS") or not parts[10].startswith("evoswarm_msgs"):
            continue
        pkg, _, _, name = parts[10].split("::")
        assert parts[11] == rihs01(f"{pkg}/msg/{name.rstrip('_')}"), (t, parts[11])
        assert len(parts[12].split(":")) == 6, f"QoS part of {t}"
        checked += 1
    assert checked >= 10, tokens
    # The arena's subscription names the operation's key: domain, topic, type, hash.
    op_token = ops[0].split("/")
    op_key = f"{d}/robot_1/operation/{op_token[10]}/{op_token[11]}"

    # Malformed samples on robot 1's operation: cut CDR, a wrong header, random bytes.
    time.sleep(0.5)
    bad = [b"\x00\x01\x00\x00\x05", b"\x07\x07\x07\x07" + bytes(20), bytes(range(40))]
    for payload in bad:
        session.put(op_key, payload, attachment=bytes(8) + bytes(8) + b"\x10" + bytes(16))
    print(f"zenoh_peer: published {len(bad)} malformed operations on {op_key}")

    rc = arena.wait(timeout=300)
    for r in robots:
        r.wait(timeout=60)
    time.sleep(0.3)
    for s in subs:
        s.undeclare()
    session.close()
    router.terminate()
    router.wait(timeout=20)
    if rc != 0:
        sys.exit(f"zenoh_peer: the arena failed ({rc}); see {out / 'arena.log'}")

    Perception, Operation = msg_type("Perception"), msg_type("Operation")
    GenomeOffer, RobotStatus = msg_type("GenomeOffer"), msg_type("RobotStatus")
    types = {"perception": Perception, "operation": Operation, "status": RobotStatus,
             "genome_offers": GenomeOffer, "offers": GenomeOffer}
    for kind, ty in types.items():
        got = seen[kind]
        assert got, f"no {kind} sample"
        keys = {k for k, _, _ in got}
        assert len(keys) == 1 and keys.pop().split("/")[-1] == rihs01(
            f"evoswarm_msgs/msg/{ty.__name__.rstrip('_')}"), f"{kind}: {keys}"
        last = {}
        for _, payload, att in got:
            m = ty.deserialize(payload)
            seq, stamp, gid = attachment(att)
            assert stamp > 1_600_000_000 * 10**9, f"{kind}: source timestamp {stamp}"
            assert seq > last.get(gid, 0), f"{kind}: sequence {seq} after {last.get(gid)}"
            last[gid] = seq
        print(f"zenoh_peer: {len(got)} {kind} samples decoded from {len(last)} writer(s)")
    cycles = [Perception.deserialize(p).cycle for _, p, _ in seen["perception"]]
    assert cycles[0] == 1 and a.cycles in cycles, (cycles[:3], cycles[-3:])
    ops = [Operation.deserialize(p) for _, p, _ in seen["operation"]]
    assert {o.robot for o in ops} == {0} and len({o.cycle for o in ops}) == a.cycles, len(ops)
    # The relayed offers robot 1 heard are robot 0's, of the epochs (every 100 cycles).
    heard = [GenomeOffer.deserialize(p) for _, p, _ in seen["offers"]]
    assert {o.robot for o in heard} == {0}, {o.robot for o in heard}
    assert {o.cycle for o in heard} == set(range(100, a.cycles + 1, 100)), sorted({o.cycle for o in heard})
    assert seen["clock"], "no /clock"
    print("zenoh_peer: ok")


if __name__ == "__main__":
    main()
