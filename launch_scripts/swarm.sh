#!/usr/bin/env bash
# A distributed evoswarm swarm from the shell: one arena_node and N robot_node processes, each
# logging to its own file in OUT/logs/, all stopped on Ctrl-C, SIGTERM or exit.
#
#   launch_scripts/swarm.sh [-n ROBOTS] [-o OUT] [-d DOMAIN_ID] [-r RESPAWN] [--host-net]
#                           [--ids FIRST..LAST] [--no-arena] [-- NODE_ARGS…]
#
# NODE_ARGS go to every node, so that all agree on the run, e.g.
#   launch_scripts/swarm.sh -n 30 -o runs/shell -- --seed 3 --set cycles=30000
#
# A swarm over several hosts: each host starts its part, robots FIRST..LAST (--ids), with the
# same NODE_ARGS and domain, on the hosts' network (--host-net) and discovery on their subnet;
# one host also runs the arena, the others give --no-arena and end when it ends the run:
#   swarm.sh -n 30 --host-net --ids 0..9 -- --set distributed.discovery=subnet \
#       --set 'distributed.networks=["10.77.0.0/24"]'                     # host A (arena)
#   swarm.sh -n 30 --host-net --ids 10..19 --no-arena -- …                # host B, and so on
#
# By default the swarm runs in a private network namespace (unshare -rn: no root needed where
# user namespaces are enabled) whose loopback gets multicast for DDS discovery; nothing changes
# on the host's network. --host-net uses the host's network instead. Binaries come from
# $EVOSWARM_BIN (default: target/release next to this script's folder).
#
# A robot that dies (exits with a failure or a signal) is started again, up to RESPAWN times
# (default 3; 0: never), and continues from its state in OUT/state/, as under `evoswarm launch`.
set -euo pipefail

n=30
out=""
domain="${ROS_DOMAIN_ID:-0}"
host_net=0
respawn=3
ids=""
arena_here=1
orig_args=("$@")
while [ $# -gt 0 ]; do
    case "$1" in
        -n) n="$2"; shift 2 ;;
        -o) out="$2"; shift 2 ;;
        -d) domain="$2"; shift 2 ;;
        -r) respawn="$2"; shift 2 ;;
        --host-net) host_net=1; shift ;;
        --ids) ids="$2"; shift 2 ;;
        --no-arena) arena_here=0; shift ;;
        --) shift; break ;;
        -h|--help) sed -n '2,25p' "$0"; exit 0 ;;
        *) echo "swarm.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
    esac
done
node_args=("$@")
case "$respawn" in ''|*[!0-9]*) echo "swarm.sh: -r $respawn is not a number (allowed: 0..1000)" >&2; exit 2 ;; esac
case "$n" in ''|*[!0-9]*) echo "swarm.sh: -n $n is not a number (allowed: 1..119)" >&2; exit 2 ;; esac
if [ "$n" -lt 1 ] || [ "$n" -gt 119 ]; then
    echo "swarm.sh: -n $n is out of range (allowed: 1..119)" >&2; exit 2
fi
first=0
last=$((n - 1))
if [ -n "$ids" ]; then
    first="${ids%%..*}"
    last="${ids##*..}"
    case "$first$last" in ''|*[!0-9]*) echo "swarm.sh: --ids $ids is not FIRST..LAST (e.g. 0..9)" >&2; exit 2 ;; esac
    if [ "$first" -gt "$last" ] || [ "$last" -ge "$n" ]; then
        echo "swarm.sh: --ids $ids is out of range (allowed: within 0..$((n - 1)) for -n $n)" >&2; exit 2
    fi
fi

if [ "$host_net" = 0 ] && [ -z "${EVOSWARM_NETNS_INSIDE:-}" ]; then
    command -v unshare >/dev/null && command -v ip >/dev/null || {
        echo "swarm.sh: unshare (util-linux) and ip (iproute2) are needed for the private network namespace; or use --host-net" >&2
        exit 2
    }
    # Same process, now inside its own network namespace with a multicast loopback.
    exec unshare -rn -- env EVOSWARM_NETNS_INSIDE=1 bash -c \
        'ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo && exec "$0" "$@"' \
        "$0" "${orig_args[@]}"
fi

here="$(cd "$(dirname "$0")" && pwd)"
bin="${EVOSWARM_BIN:-$here/../target/release}"
for b in arena_node robot_node; do
    [ -x "$bin/$b" ] || { echo "swarm.sh: $bin/$b not found (cargo build --release, or set EVOSWARM_BIN)" >&2; exit 2; }
done
out="${out:-runs/shell-$(date +%Y%m%d-%H%M%S)}"
mkdir -p "$out/logs"
export ROS_DOMAIN_ID="$domain"

pids=()
stop() {
    trap - INT TERM EXIT
    [ ${#pids[@]} -gt 0 ] || return 0
    kill -TERM "${pids[@]}" 2>/dev/null || true
    for _ in 1 2 3 4 5 6 7 8 9 10; do
        alive=0
        for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
        [ "$alive" = 0 ] && return 0
        sleep 0.2
    done
    kill -KILL "${pids[@]}" 2>/dev/null || true
}
trap 'echo "swarm.sh: interrupted; stopping every process" >&2; stop; exit 130' INT
trap 'echo "swarm.sh: terminated; stopping every process" >&2; stop; exit 143' TERM
trap stop EXIT

# Robot i, started again when it dies, up to $respawn times; SIGTERM goes on to the robot (which
# writes its state and exits).
robot() {
    local i=$1 tries=0 child st
    trap 'kill -TERM "$child" 2>/dev/null; wait "$child"; exit 143' TERM
    while :; do
        "$bin/robot_node" --robot "$i" --set "robots=$n" "${node_args[@]}" \
            --state-dir "$out/state" --ros-args -r "__ns:=/robot_$i" >>"$out/logs/robot_$i.log" 2>&1 &
        child=$!
        st=0
        wait "$child" || st=$?
        [ "$st" = 0 ] && return 0
        if [ "$tries" -ge "$respawn" ]; then
            echo "swarm.sh: robot $i exited ($st); not started again (-r $respawn)" >&2
            return "$st"
        fi
        tries=$((tries + 1))
        echo "swarm.sh: robot $i exited ($st); starting it again from its state ($tries of $respawn)" >&2
        sleep 0.2
    done
}

robots=()
for ((i = first; i <= last; i++)); do
    robot "$i" &
    robots+=($!)
    pids+=($!)
done
status=0
if [ "$arena_here" = 0 ]; then
    # The arena runs on another host: this part ends when its robots have ended.
    for p in "${robots[@]}"; do wait "$p" || status=$?; done
    exit "$status"
fi
"$bin/arena_node" --out "$out" --set "robots=$n" "${node_args[@]}" \
    > >(tee "$out/logs/arena.log") 2>&1 &
arena=$!
pids+=("$arena")
wait "$arena" || status=$?
# The robots exit on the arena's end-of-run message; stop() takes care of any that did not.
exit "$status"
