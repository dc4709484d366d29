"""A robot driver written apart from evoswarm, in Eclipse Cyclone DDS (Python binding), that plays
robot 0's body over the standard interfaces (`distributed.link = "standard"`, docs/PROTOCOL.md):

- its own small world: a box of 400 x 300 mm, the robot a disc of 26 mm, its own kinematics
  (velocities held for one period), a crash when the body would leave the box (it stays);
- every period (11 ms, its own clock): the seven IR sensors as sensor_msgs/Range on
  /robot_0/ir (frame robot_0/ir_<k>, range in m along the sensor's direction, +inf out of
  reach), crashes on /robot_0/events; the robot's motion from geometry_msgs/Twist on
  /robot_0/cmd_vel;
- two malformed readings the robot must count and drop (a NaN range, a foreign frame).

It starts one robot_node (robots = 1, no arena) and checks that it evolves against this body:
its statuses show behaviour mutations that changed its automaton, its fitness changes, the
commands it sends are in SI units within the Jasmine's limits, and the body moved and turned.
Run it inside a network namespace whose loopback has multicast (the Rust test
`distributed::a_robot_evolves_against_an_independent_standard_driver` does).

    python3 tests/interop/standard_driver.py --bin-dir target/release --out /tmp/x --domain 40
"""

import argparse
import math
import pathlib
import subprocess
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from cyclone_interop import HEADER, TIME, VECTOR3, msg_type, struct, t, valid  # noqa: E402
from cyclone_interop import DataReader, DataWriter, DomainParticipant, Policy, Qos, Topic, duration  # noqa: E402

RANGE = struct("sensor_msgs", "Range", {
    "header": HEADER, "radiation_type": t.uint8, "field_of_view": t.float32,
    "min_range": t.float32, "max_range": t.float32, "range": t.float32})
TWIST = struct("geometry_msgs", "Twist", {"linear": VECTOR3, "angular": VECTOR3})

PERIOD = 0.011          # s, the Jasmine's cycle
WIDTH, HEIGHT = 400.0, 300.0   # mm
RADIUS = 13.0           # mm
# Sensor k: direction from the heading (deg), cone (deg), and its reach (mm): the distance at
# which the Jasmine's reading d(x) = 255 * 51^((13 - x*B)/150) drops to 0 (B = 0.75 for sensor 1).
SENSORS = [(0, 20, 0.75)] + [(60 * (k - 2), 60, 1.0) for k in range(2, 8)]


def reach(b):
    return (13 + 150 * math.log(255) / math.log(51)) / b


def wall_distance(x, y, angle):
    """Distance (mm) from (x, y) along `angle` (rad) to the box's wall."""
    best = math.inf
    c, s = math.cos(angle), math.sin(angle)
    if c > 1e-12:
        best = min(best, (WIDTH - x) / c)
    if c < -1e-12:
        best = min(best, -x / c)
    if s > 1e-12:
        best = min(best, (HEIGHT - y) / s)
    if s < -1e-12:
        best = min(best, -y / s)
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin-dir", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--cycles", type=int, default=1500)
    a = ap.parse_args()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    cycles = a.cycles
    robot = subprocess.Popen(
        [f"{a.bin_dir}/robot_node", "--robot", "0", "--domain-id", str(a.domain),
         "--seed", "3", "--set", "robots=1", "--set", f"cycles={cycles}",
         "--set", "record.interval=50", "--set", "distributed.clock=realtime",
         "--set", "distributed.link=standard", "--set", "brain.t_mut=20",
         # A robot on its own driver has no arena to pass offers on (docs/PROTOCOL.md).
         "--set", "distributed.offers=shared",
         "--set", "brain.t_trans=100", "--set", "brain.translator_mutation.epsilon=0.01"],
        stderr=open(out / "robot_0.log", "w"))

    xcdr1 = Policy.DataRepresentation(use_cdrv0_representation=True)
    reliable = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(16), xcdr1)
    sensor = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(14), xcdr1)
    dp = DomainParticipant(a.domain)
    BodyEvents, RobotStatus = msg_type("BodyEvents"), msg_type("RobotStatus")
    ir = DataWriter(dp, Topic(dp, "rt/robot_0/ir", RANGE, qos=sensor), qos=sensor)
    events = DataWriter(dp, Topic(dp, "rt/robot_0/events", BodyEvents, qos=reliable), qos=reliable)
    cmd_vel = DataReader(dp, Topic(dp, "rt/robot_0/cmd_vel", TWIST, qos=reliable), qos=reliable)
    status = DataReader(dp, Topic(dp, "rt/robot_0/status", RobotStatus, qos=reliable), qos=reliable)

    x, y, heading = WIDTH / 2, HEIGHT / 2, 0.0
    v = w = 0.0
    crashes, moved, turned = 0, 0.0, 0.0
    twists, statuses = [], []
    start = time.monotonic()
    cycle = 0
    malformed_sent = False
    while robot.poll() is None and cycle < cycles + 200:
        cycle += 1
        # The motion of the last period, with the newest command.
        for tw in valid(cmd_vel.take(N=64)):
            twists.append(tw)
            v, w = tw.linear.x, tw.angular.z
        step = v * PERIOD * 1000.0
        nx, ny = x + step * math.cos(heading), y + step * math.sin(heading)
        crashed = False
        if step > 0 and not (RADIUS <= nx <= WIDTH - RADIUS and RADIUS <= ny <= HEIGHT - RADIUS):
            crashed = True
            crashes += 1
        elif step > 0:
            x, y = nx, ny
            moved += step
        heading += w * PERIOD
        turned += abs(w * PERIOD)
        ns = cycle * int(PERIOD * 1e9)
        stamp = TIME(sec=ns // 10**9, nanosec=ns % 10**9)
        if crashed:
            events.write(BodyEvents(header=HEADER(stamp=stamp, frame_id="robot_0/base_link"),
                                    collisions=1, gate_passings=0))
        for k, (direction, cone, b) in enumerate(SENSORS, start=1):
            d = wall_distance(x, y, heading + math.radians(direction))
            far = reach(b)
            ir.write(RANGE(header=HEADER(stamp=stamp, frame_id=f"robot_0/ir_{k}"),
                           radiation_type=1, field_of_view=math.radians(cone),
                           min_range=RADIUS / b / 1000, max_range=far / 1000,
                           range=math.inf if d > far else d / 1000))
        if cycle == 300 and not malformed_sent:
            malformed_sent = True
            bad = dict(radiation_type=1, field_of_view=0.3, min_range=0.01, max_range=0.2)
            ir.write(RANGE(header=HEADER(stamp=stamp, frame_id="robot_0/ir_3"), range=math.nan, **bad))
            ir.write(RANGE(header=HEADER(stamp=stamp, frame_id="camera"), range=0.1, **bad))
        statuses.extend(valid(status.take(N=64)))
        # Its own clock: the next period from the start, whatever this one took.
        time.sleep(max(0.0, start + cycle * PERIOD - time.monotonic()))
    try:
        robot.wait(timeout=30)
    except subprocess.TimeoutExpired:
        robot.kill()
    statuses.extend(valid(status.take(N=256)))

    def check(ok, what):
        if not ok:
            log = (out / "robot_0.log").read_text()
            sys.exit(f"standard_driver: FAILED: {what}\nrobot log:\n{log}")

    check(robot.returncode == 0, f"robot_node exit {robot.returncode}")
    run = sorted([s for s in statuses if not s.handshake], key=lambda s: s.cycle)
    check(run and run[-1].cycle == cycles, f"status cycles {[s.cycle for s in run][-5:]}")
    last = run[-1]
    check(last.behaviour_changes >= 5 and last.states > 0,
          f"the robot did not evolve: {last.behaviour_changes} behaviour changes, {last.states} states")
    check(len({s.fitness for s in run}) >= 3, f"fitness never changed: {[s.fitness for s in run]}")
    check(last.dropped_messages == 2, f"the two malformed readings: dropped {last.dropped_messages}")
    vmax, wmax = 0.004 / PERIOD, math.radians(10) / PERIOD
    check(all(0 <= tw.linear.x <= vmax + 1e-9 and abs(tw.angular.z) <= wmax + 1e-9 for tw in twists),
          "a twist beyond the Jasmine's 4 mm and 10 degrees per cycle")
    check(moved > 10 and turned > 0.5, f"the body moved {moved:.0f} mm and turned {turned:.1f} rad")
    print(f"standard_driver: ok: robot 0 ran {last.cycle} cycles on this driver; "
          f"{len(twists)} twists; the body moved {moved:.0f} mm, turned {math.degrees(turned):.0f} deg, "
          f"crashed {crashes} times; {last.behaviour_changes} behaviour changes, "
          f"{last.states} states, fitness {last.fitness:.2f}; 2 malformed readings dropped")


if __name__ == "__main__":
    main()
