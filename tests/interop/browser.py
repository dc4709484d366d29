"""Opens the evoswarm view in a real browser (headless Chromium, driven over the DevTools
protocol) and checks what a person would see, from the page's DOM: N robots drawn, the cycle
advancing, the time series growing, and a click on a robot showing its automaton. Saves a
screenshot. Prints one JSON line with what it saw; exits 1 (with the reason) when a check fails.

usage: browser.py URL --robots N --screenshot PNG [--pause]
  --pause: press the page's pause button before the click (an embedded run), then play again
"""
import argparse
import base64
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.request

import websocket  # websocket-client


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    sys.exit("browser: no chromium found (apt-get install chromium)")


class Page:
    """One page of a headless Chromium, spoken to over the DevTools protocol."""

    def __init__(self, width=1400, height=1150):
        self.profile = tempfile.mkdtemp(prefix="evoswarm-chromium-")
        self.proc = subprocess.Popen(
            [chromium(), "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--disable-dev-shm-usage", "--remote-debugging-address=127.0.0.1",
             "--remote-debugging-port=0", "--remote-allow-origins=*",
             f"--user-data-dir={self.profile}", f"--window-size={width},{height}", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        port, deadline = None, time.time() + 30
        while port is None and time.time() < deadline:
            line = self.proc.stderr.readline()
            m = re.search(r"DevTools listening on ws://127\.0\.0\.1:(\d+)/", line)
            if m:
                port = int(m.group(1))
        if port is None:
            sys.exit("browser: chromium did not open its DevTools port")
        targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list"))
        page = next(t for t in targets if t["type"] == "page")
        self.ws = websocket.create_connection(page["webSocketDebuggerUrl"], timeout=30)
        self.next_id = 0

    def call(self, method, **params):
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            m = json.loads(self.ws.recv())
            if m.get("id") == self.next_id:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m["result"]

    def js(self, expr):
        r = self.call("Runtime.evaluate", expression=expr, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expr}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def wait(self, expr, timeout, what):
        deadline = time.time() + timeout
        while time.time() < deadline:
            v = self.js(expr)
            if v:
                return v
            time.sleep(0.2)
        fail(f"{what} (waited {timeout} s for `{expr}`)")

    def click(self, selector):
        """A real mouse click at the middle of the element's box."""
        box = self.js(f"(() => {{ const r = document.querySelector('{selector}').getBoundingClientRect();"
                      " return [r.x + r.width / 2, r.y + r.height / 2]; })()")
        for kind in ("mousePressed", "mouseReleased"):
            self.call("Input.dispatchMouseEvent", type=kind, x=box[0], y=box[1], button="left", clickCount=1)

    def close(self):
        self.proc.kill()
        self.proc.wait()
        shutil.rmtree(self.profile, ignore_errors=True)


def fail(why):
    print(f"browser: FAILED: {why}", file=sys.stderr)
    sys.exit(1)


def main():
    a = argparse.ArgumentParser()
    a.add_argument("url")
    a.add_argument("--robots", type=int, required=True)
    a.add_argument("--screenshot", required=True)
    a.add_argument("--pause", action="store_true")
    a.add_argument("--seek", type=int, help="a replay: move the time slider to this cycle")
    a.add_argument("--click-after", type=int, default=0,
                   help="wait until this cycle before the click (automata have grown by then)")
    args = a.parse_args()
    page = Page()
    try:
        page.call("Page.enable")
        page.call("Page.navigate", url=args.url)
        n = args.robots
        page.wait(f"document.querySelectorAll('#field .robot').length === {n}", 30,
                  f"{n} robots drawn")
        page.wait("document.querySelectorAll('#field .robot:not([visibility])').length > 0", 30,
                  "a robot at its pose")
        cycle = lambda: int(page.js("document.getElementById('cycle').textContent"))
        points = lambda: int(page.js(
            "(() => { const l = document.querySelector('#chart-fitness .series-line');"
            " return l ? Number(l.dataset.n) : 0; })()") or 0)
        c1, p1 = cycle(), points()
        page.wait(f"Number(document.getElementById('cycle').textContent) > {c1}", 30,
                  "the cycle advancing")
        page.wait(f"(() => {{ const l = document.querySelector('#chart-fitness .series-line');"
                  f" return l && Number(l.dataset.n) > {p1}; }})()", 60, "the time series growing")
        c2, p2 = cycle(), points()
        if args.pause:
            page.wait(f"Number(document.getElementById('cycle').textContent) >= {args.click_after}",
                      120, f"cycle {args.click_after}")
            page.click("#pause")
            page.wait("document.getElementById('status').textContent === 'paused'", 10, "paused")
            paused_at = cycle()
            time.sleep(1.0)
            if cycle() != paused_at:
                fail(f"the run went on while paused ({paused_at} → {cycle()})")
            page.click("#step")
            page.wait(f"Number(document.getElementById('cycle').textContent) > {paused_at}", 10,
                      "a single step")
        page.wait(f"Number(document.getElementById('cycle').textContent) >= {args.click_after}", 120,
                  f"cycle {args.click_after}")
        # A click on a robot shows its automaton: the panel names it, and its automaton (text
        # and drawing) is the one the server has for that robot.
        target = n // 2
        shown = None
        for _ in range(5):
            page.click(f'#field .robot[data-id="{target}"]')
            try:
                page.wait(f"document.getElementById('robot-panel').dataset.robot === '{target}'", 3,
                          "the clicked robot's panel")
                shown = target
                break
            except SystemExit:
                continue
        if shown is None:
            fail(f"a click on robot {target} did not show it")
        page.wait("document.getElementById('robot-automaton-text').textContent.length > 0 || "
                  "document.querySelector('#robot-automaton text') !== null", 10, "an automaton shown")
        # The page's automaton (text and drawing) is the server's for that robot. A live swarm
        # evolves under the page: the page asks again and the server's copy is taken right
        # after, until the two are of one moment.
        for _ in range(10):
            page.js("showRobot().then(() => 0)")
            want = page.js(f"fetch('/api/robot/{target}').then(r => r.json())")
            text = page.js("document.getElementById('robot-automaton-text').textContent")
            drawn = page.js("document.querySelectorAll('#robot-automaton .state').length")
            states = len((want.get("behaviour_graph") or {}).get("states", []))
            if text == (want.get("behaviour") or "") and drawn == states:
                break
            time.sleep(0.1)
        else:
            fail(f"robot {target}: the page shows {drawn} states / {text!r}, the server {states} / {want.get('behaviour')!r}")
        seeked = None
        if args.seek is not None:
            page.js(f"(() => {{ const s = document.getElementById('seek'); s.value = {args.seek};"
                    " s.dispatchEvent(new Event('change')); })()")
            page.wait(f"Number(document.getElementById('cycle').textContent) === {args.seek}", 20,
                      f"the slider at cycle {args.seek}")
            seeked = cycle()
        if args.pause:
            page.click("#pause")
        png = base64.b64decode(page.call("Page.captureScreenshot", format="png")["data"])
        os.makedirs(os.path.dirname(os.path.abspath(args.screenshot)), exist_ok=True)
        with open(args.screenshot, "wb") as f:
            f.write(png)
        print(json.dumps({"robots": n, "cycles": [c1, c2], "series_points": [p1, p2],
                          "clicked": target, "seeked": seeked, "automaton_states": drawn, "automaton_text": text,
                          "screenshot_bytes": len(png)}))
        print("browser: ok")
    finally:
        page.close()


if __name__ == "__main__":
    main()
