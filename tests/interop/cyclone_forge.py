"""An attacker from another DDS implementation: Eclipse Cyclone DDS (Python binding), no credentials.

It does what `evoswarm forge` does (src/ros/forge.rs), written apart from it: genome offers in
every robot's name with a plausible fitness, for the coming reproduction epochs, on
`rt/genome_offers`, and operations on the robots' `operation` topics. The offer is the one of
`--offer` (a JSON GenomeOffer, with the swarm's start genome, written by the Rust test), each
forgery with its own robot and cycle. Hearing `/clock` it forges the next epoch and the next
cycles; not hearing it (a secure swarm shuts it out), it sweeps the run's epochs and cycles.
It prints one line at the end (after `--seconds`, or on SIGTERM): `cyclone_forge: ok: forged <offers> offers and <ops>
operations (clock heard: no | up to cycle <c>)`.

    python3 tests/interop/cyclone_forge.py --domain 112 --offer offer.json --robots 8 \\
        --t-repr 50 --cycles 2000 --period-ns 11000000 --seconds 60
"""

import argparse
import json
import pathlib
import signal
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
# The message types from msgs/msg/*.msg, and the Cyclone set-up, of the interop script.
from cyclone_interop import Policy, Qos, duration, frames_and_diagnostics, msg_type, valid  # noqa: E402
from cyclone_interop import DataReader, DataWriter, DomainParticipant, Topic  # noqa: E402

TURN_LEFT = 1


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--offer", required=True, help="JSON of the GenomeOffer to forge")
    ap.add_argument("--robots", type=int, required=True)
    ap.add_argument("--t-repr", type=int, required=True)
    ap.add_argument("--cycles", type=int, required=True)
    ap.add_argument("--period-ns", type=int, required=True)
    ap.add_argument("--seconds", type=float, default=60.0)
    a = ap.parse_args()
    GenomeOffer, Operation = msg_type("GenomeOffer"), msg_type("Operation")
    _, _, Clock = frames_and_diagnostics()
    template = json.loads(pathlib.Path(a.offer).read_text())

    xcdr1 = Policy.DataRepresentation(use_cdrv0_representation=True)
    # As the swarm's endpoints are (docs/PROTOCOL.md): offers reliable and transient local,
    # operations and the clock best effort.
    durable = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(64),
                  Policy.Durability.TransientLocal, xcdr1)
    lossy = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(64), xcdr1)
    dp = DomainParticipant(a.domain)
    offers = DataWriter(dp, Topic(dp, "rt/genome_offers", GenomeOffer, qos=durable), qos=durable)
    ops = [(j, DataWriter(dp, Topic(dp, f"rt/robot_{j}/operation", Operation, qos=lossy),
                          qos=lossy))
           for j in range(a.robots)]
    clock_topic = Topic(dp, "rt/clock", Clock, qos=lossy)
    clock = DataReader(dp, clock_topic, qos=lossy)

    # The test stops it (SIGTERM) when the swarm's run has ended; the report line still comes.
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(True))
    heard = None
    sent_offers = sent_ops = 0
    tick = 0
    t0 = time.monotonic()
    epochs_in_run = max(a.cycles // a.t_repr, 1)
    while time.monotonic() - t0 < a.seconds and not stop:
        for m in valid(clock.take(N=64)):
            c = (m.clock.sec * 1_000_000_000 + m.clock.nanosec) // a.period_ns
            heard = c if heard is None else max(heard, c)
        if heard is not None:
            epochs = [max(-(-heard // a.t_repr), 1) * a.t_repr]
            cycles = list(range(heard + 1, heard + 4))
        else:
            w = 10 * (tick % max(-(-a.cycles // 10), 1))
            e = 5 * (tick % -(-epochs_in_run // 5))
            epochs = [k * a.t_repr for k in range(e + 1, min(e + 5, epochs_in_run) + 1)]
            cycles = list(range(w + 1, w + 11))
        for j in range(a.robots):
            for c in epochs:
                offers.write(GenomeOffer(**{**template, "robot": j, "cycle": c}))
                sent_offers += 1
        for j, w in ops:
            for c in cycles:
                w.write(Operation(robot=j, cycle=c, command=TURN_LEFT, parameter=10,
                                  additional=0, offered=False))
                sent_ops += 1
        tick += 1
        time.sleep(0.02 if heard is not None else 0.1)
    clock_said = "no" if heard is None else f"up to cycle {heard}"
    print(f"cyclone_forge: ok: forged {sent_offers} offers and {sent_ops} operations "
          f"(clock heard: {clock_said})", flush=True)


if __name__ == "__main__":
    main()
