// evoswarm view: draws the frames of /api/frame and /ws (src/view/scene.rs) as SVG.
"use strict";

const NS = "http://www.w3.org/2000/svg";
const $ = (id) => document.getElementById(id);
let frame = null;
let selected = null; // a robot id, or null for the best robot
let lastRobotFetch = 0;
let seeking = false;

function el(tag, attrs, parent) {
  const e = document.createElementNS(NS, tag);
  for (const k in attrs) e.setAttribute(k, attrs[k]);
  if (parent) parent.appendChild(e);
  return e;
}

// Fitness to colour: red (low) through yellow to green (the swarm's best now).
function colour(f, max) {
  if (f === null || f === undefined) return "#bbb";
  const t = max > 0 ? Math.max(0, Math.min(1, f / max)) : 0;
  return `hsl(${Math.round(120 * t)}, 75%, 45%)`;
}

function drawField(f) {
  const svg = $("field");
  const fd = f.field;
  const H = fd.height;
  svg.setAttribute("viewBox", `-10 -10 ${fd.width + 20} ${fd.height + 20}`);
  let walls = svg.querySelector("#walls");
  if (!walls) {
    walls = el("g", { id: "walls" }, svg);
    el("rect", { x: 0, y: 0, width: fd.width, height: fd.height, fill: "none", stroke: "#333", "stroke-width": 6 }, walls);
    if (fd.wall_x !== null && fd.wall_x !== undefined) {
      const lo = fd.gate_y - fd.gate_width / 2, hi = fd.gate_y + fd.gate_width / 2;
      el("line", { x1: fd.wall_x, y1: H, x2: fd.wall_x, y2: H - lo, stroke: "#333", "stroke-width": 6 }, walls);
      el("line", { x1: fd.wall_x, y1: H - hi, x2: fd.wall_x, y2: 0, stroke: "#333", "stroke-width": 6 }, walls);
      el("rect", { id: "gate", x: fd.wall_x - 8, y: H - hi, width: 16, height: fd.gate_width, fill: "#1a7", "fill-opacity": 0.15 }, walls);
    }
    el("g", { id: "trails" }, svg);
    el("g", { id: "events" }, svg);
    el("g", { id: "robots" }, svg);
  }
  const maxFit = Math.max(0, ...f.robots.map((r) => r.fitness || 0));
  const trails = svg.querySelector("#trails"), robots = svg.querySelector("#robots");
  const size = Math.max(fd.robot_size / 2, 10);
  const shown = selected === null ? f.best : selected;
  f.robots.forEach((r, i) => {
    let g = robots.querySelector(`[data-id="${i}"]`);
    let tr = trails.querySelector(`[data-id="${i}"]`);
    if (!g) {
      g = el("g", { class: "robot", "data-id": i }, robots);
      el("title", {}, g);
      el("circle", { class: "hit", r: size * 3, fill: "transparent" }, g); // robots are small: a wider target
      el("circle", { class: "body", r: size, stroke: "#222", "stroke-width": 2 }, g);
      el("line", { x1: 0, y1: 0, x2: size * 1.6, y2: 0, stroke: "#111", "stroke-width": 3 }, g);
      g.addEventListener("click", () => select(i));
      tr = el("polyline", { class: "trail", "data-id": i }, trails);
    }
    const c = colour(r.fitness, maxFit);
    g.querySelector("circle.body").setAttribute("fill", c);
    g.querySelector("title").textContent = `robot ${i}: fitness ${r.fitness === null ? "?" : r.fitness.toFixed(2)}, ${r.states ?? "?"} states${r.senses ? ", senses" : ""}`;
    g.classList.toggle("selected", i === shown);
    if (r.pose) {
      const [x, y, h] = r.pose;
      g.setAttribute("transform", `translate(${x},${H - y}) rotate(${-h})`);
      g.removeAttribute("visibility");
    } else {
      g.setAttribute("visibility", "hidden");
    }
    tr.setAttribute("stroke", c);
    tr.setAttribute("points", r.trail.map(([x, y]) => `${x},${H - y}`).join(" "));
  });
  const ev = svg.querySelector("#events");
  ev.replaceChildren();
  for (const e of f.events) {
    const age = f.cycle - e.cycle;
    if (age > 400) continue;
    el("circle", { class: `event event-${e.kind}`, cx: e.x, cy: H - e.y, r: 14, "fill-opacity": Math.max(0.15, 1 - age / 400), "data-cycle": e.cycle }, ev);
  }
}

// One chart: lines of `keys` over the series' cycles.
function chart(id, series, keys, colours, labels) {
  let svg = $(id);
  if (!svg) {
    svg = el("svg", { id, class: "chart", viewBox: "0 0 600 120", preserveAspectRatio: "none" }, $("series"));
  }
  svg.replaceChildren();
  if (series.length === 0) return;
  const c0 = series[0].cycle, c1 = Math.max(series[series.length - 1].cycle, c0 + 1);
  let max = 0, min = 0;
  for (const p of series) for (const k of keys) { max = Math.max(max, p[k]); min = Math.min(min, p[k]); }
  if (max - min <= 0) max = min + 1;
  const y = (v) => 115 - (105 * (v - min)) / (max - min);
  if (min < 0) el("line", { x1: 0, x2: 600, y1: y(0), y2: y(0), stroke: "#ccc", "vector-effect": "non-scaling-stroke" }, svg);
  keys.forEach((k, j) => {
    const pts = series.map((p) => `${(600 * (p.cycle - c0)) / (c1 - c0)},${y(p[k])}`).join(" ");
    el("polyline", { class: "series-line", "data-key": k, "data-n": series.length, points: pts, fill: "none", stroke: colours[j], "stroke-width": 1.5, "vector-effect": "non-scaling-stroke" }, svg);
    const t = el("text", { x: 4 + 150 * j, y: 10, fill: colours[j] }, svg);
    t.textContent = `${labels[j]} ${series[series.length - 1][k].toFixed(2)}`;
  });
  const t = el("text", { x: 470, y: 10 }, svg);
  t.textContent = `${min.toFixed(1)} .. ${max.toFixed(1)}, cycle ${c1}`;
}

function drawSeries(f) {
  const s = f.series;
  chart("chart-fitness", s, ["fitness", "max_fitness"], ["#06c", "#9bd"], ["mean fitness", "best"]);
  chart("chart-gate", s, ["gate_passings", "collisions"], ["#1a7", "#d33"], ["gate passings", "collisions"]);
  chart("chart-size", s, ["states", "sensing"], ["#a60", "#70a"], ["states", "sensing share"]);
}

function drawAutomaton(svg, g) {
  svg.replaceChildren();
  const states = g ? g.states : [];
  if (!states.length) {
    const t = el("text", { x: 10, y: 20 }, svg);
    t.textContent = g && g.error ? `does not parse: ${g.error}` : "empty automaton (outputs Stop)";
    return;
  }
  const W = 420, H = 300, R = Math.min(W, H) / 2 - 40, cx = W / 2, cy = H / 2;
  svg.setAttribute("viewBox", `0 0 ${W} ${H}`);
  const defs = el("defs", {}, svg);
  const m = el("marker", { id: "arrow", viewBox: "0 0 10 10", refX: 10, refY: 5, markerWidth: 6, markerHeight: 6, orient: "auto" }, defs);
  el("path", { d: "M0,0 L10,5 L0,10 z", fill: "#666" }, m);
  const pos = {};
  states.forEach((s, i) => {
    const a = (2 * Math.PI * i) / states.length - Math.PI / 2;
    pos[s.name] = [cx + R * Math.cos(a), cy + R * Math.sin(a)];
  });
  const r = 16;
  for (const e of g.edges) {
    const [x1, y1] = pos[e.from], [x2, y2] = pos[e.to] || pos[e.from];
    const t = el("title", {});
    t.textContent = `${e.from} → ${e.to}: ${e.cond}`;
    if (e.from === e.to) {
      const p = el("path", { class: "edge", d: `M${x1 - 8},${y1 - r} C${x1 - 30},${y1 - 60} ${x1 + 30},${y1 - 60} ${x1 + 8},${y1 - r}`, fill: "none", stroke: "#999", "marker-end": "url(#arrow)" }, svg);
      p.appendChild(t);
      continue;
    }
    const dx = x2 - x1, dy = y2 - y1, d = Math.hypot(dx, dy) || 1;
    const nx = -dy / d * 12, ny = dx / d * 12; // bend to the left so that two directions show apart
    const sx = x1 + (dx / d) * r, sy = y1 + (dy / d) * r, ex = x2 - (dx / d) * r, ey = y2 - (dy / d) * r;
    const p = el("path", { class: "edge", d: `M${sx},${sy} Q${(sx + ex) / 2 + nx},${(sy + ey) / 2 + ny} ${ex},${ey}`, fill: "none", stroke: "#999", "marker-end": "url(#arrow)" }, svg);
    p.appendChild(t);
  }
  states.forEach((s, i) => {
    const [x, y] = pos[s.name];
    const gs = el("g", { class: "state", "data-name": s.name }, svg);
    if (i === 0) el("circle", { cx: x, cy: y, r: r + 4, fill: "none", stroke: "#345" }, gs);
    el("circle", { cx: x, cy: y, r, fill: "#eef4fb", stroke: "#345" }, gs);
    const t = el("text", { x, y: y + 3, "text-anchor": "middle" }, gs);
    t.textContent = s.name;
    const o = el("text", { x, y: y + r + 12, "text-anchor": "middle", fill: "#a40" }, gs);
    o.textContent = s.op;
  });
}

async function showRobot() {
  const id = selected === null ? "best" : selected;
  lastRobotFetch = Date.now();
  let r;
  try {
    const res = await fetch(`/api/robot/${id}`);
    if (!res.ok) return;
    r = await res.json();
  } catch (e) {
    return;
  }
  $("robot-panel").dataset.robot = r.id;
  $("robot-title").textContent = `${selected === null ? "Best robot" : "Robot"}: ${r.id}`;
  const s = r.status;
  $("robot-info").innerHTML = s
    ? `<table><tr><td>fitness</td><td><b>${s.fitness.toFixed(3)}</b></td><td>status of cycle</td><td>${s.cycle}</td></tr>
       <tr><td>MARB</td><td>${s.states} states, ${s.transitions} transitions${s.senses ? ", senses" : ""}</td><td>MAPT</td><td>${s.translator_states} states</td></tr>
       <tr><td>adoptions</td><td>${s.adoptions}</td><td>behaviour changes</td><td>${s.behaviour_changes}</td></tr></table>`
    : "no status heard yet";
  drawAutomaton($("robot-automaton"), r.behaviour_graph);
  $("robot-automaton-text").textContent = r.behaviour ?? "";
  const gene = (g) => (g ? `${g.length} bytes: ${g.slice(0, 120).join(" ")}${g.length > 120 ? " …" : ""}` : "");
  $("robot-genes").textContent = `behaviour: ${gene(r.behaviour_gene)}\ntranslator: ${gene(r.translator_gene)}`;
  $("robot-lineage").textContent = r.lineage.length
    ? r.lineage.map((a) => `cycle ${a.cycle}: took robot ${a.from}'s genome`).join("\n")
    : "no adoption yet";
}

function select(i) {
  selected = selected === i ? null : i;
  showRobot();
  if (frame) drawField(frame);
}

function render(f) {
  frame = f;
  $("title").textContent = f.title || "evoswarm";
  $("note").textContent = f.note || "";
  $("note").hidden = !f.note;
  $("cycle").textContent = f.cycle;
  $("mode").textContent = { live: "live swarm", embedded: "embedded run", replay: "replay" }[f.mode] || f.mode;
  $("events-total").textContent = `${f.events_total} events`;
  const c = f.control;
  $("controls").hidden = f.mode === "live";
  $("pause").textContent = c.paused ? "play" : "pause";
  if (document.activeElement !== $("speed")) $("speed").value = c.speed;
  $("seek-box").hidden = f.mode !== "replay";
  if (f.mode === "replay" && !seeking) {
    $("seek").max = c.end;
    $("seek").value = f.cycle;
    $("seek-label").textContent = `${f.cycle} / ${c.end}`;
  }
  $("status").textContent = c.finished ? "finished" : c.paused ? "paused" : "";
  drawField(f);
  drawSeries(f);
  if (Date.now() - lastRobotFetch > 1500) showRobot();
}

async function control(body) {
  await fetch("/api/control", { method: "POST", headers: { "content-type": "application/json" }, body: JSON.stringify(body) });
}

$("pause").addEventListener("click", () => control({ pause: !(frame && frame.control.paused) }));
$("step").addEventListener("click", () => control({ step: 1 }));
$("speed").addEventListener("change", (e) => control({ speed: Number(e.target.value) }));
$("seek").addEventListener("input", (e) => { seeking = true; $("seek-label").textContent = `${e.target.value} / ${e.target.max}`; });
$("seek").addEventListener("change", (e) => { seeking = false; control({ seek: Number(e.target.value) }); });

function connect() {
  const ws = new WebSocket(`ws://${location.host}/ws`);
  ws.onmessage = (m) => render(JSON.parse(m.data));
  ws.onclose = () => setTimeout(connect, 1000);
}

fetch("/api/frame").then((r) => r.json()).then(render).then(showRobot).finally(connect);
