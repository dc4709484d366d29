#!/usr/bin/env bash
# What watching costs a distributed swarm: cycles/s of a lockstep launch alone, with --view (and
# a client that reads a frame every 100 ms, as the page's push channel sends them) and with
# --record, each RUNS times; the recording's size. The figures of README.md "Watch, record and
# replay" and docs/PROTOCOL.md come from this script.
#
# usage: launch_scripts/watch_cost.sh [ROBOTS [CYCLES [RUNS]]]   (default 30 5000 2)
set -euo pipefail
robots=${1:-30} cycles=${2:-5000} runs=${3:-2}
here=$(cd "$(dirname "$0")/.." && pwd)
evoswarm=${EVOSWARM:-$here/target/release/evoswarm}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

speed() { python3 -c "import json,sys; print(round(json.load(open(sys.argv[1]))['execution']['cycles_per_s']))" "$1/summary.json"; }

for run in $(seq "$runs"); do
    for how in alone view record; do
        out=$tmp/$how-$run
        case $how in
        alone) "$evoswarm" launch --robots "$robots" --set cycles="$cycles" --quiet --out "$out" >/dev/null ;;
        record) "$evoswarm" launch --robots "$robots" --set cycles="$cycles" --quiet --out "$out" --record >/dev/null ;;
        view)
            "$evoswarm" launch --robots "$robots" --set cycles="$cycles" --quiet --out "$out" \
                --view --port 0 >"$tmp/url" &
            launcher=$!
            until grep -q "open http" "$tmp/url" 2>/dev/null; do sleep 0.05; done
            url=$(sed -n 's/.*open \(http[^ ]*\).*/\1/p' "$tmp/url")
            python3 - "$url" "$launcher" <<'PY' &
import json, os, sys, time, urllib.request
url, launcher = sys.argv[1], int(sys.argv[2])
while os.path.exists(f"/proc/{launcher}"):
    try:
        json.load(urllib.request.urlopen(url + "api/frame", timeout=2))
    except Exception:
        pass
    time.sleep(0.1)
PY
            wait "$launcher"
            ;;
        esac
        line="$how run $run: $(speed "$out") cycles/s"
        if [ "$how" = record ]; then
            line="$line, recording $(du -b "$out"/rosbag2/*.mcap | cut -f1) bytes"
        fi
        echo "$line"
    done
done
