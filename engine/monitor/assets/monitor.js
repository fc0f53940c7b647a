// The bt-run monitor page. Everything it shows is a function of the records received so far
// (the `--events` JSON lines, docs/events.md), so a live run, a reloaded page and a replay with
// its slider all draw from the same fold over the same records.
"use strict";

const SVG = "http://www.w3.org/2000/svg";
const $ = (id) => document.getElementById(id);

let nodes = [];          // from the `tree` record
let byPath = new Map();  // node path -> index
let tracked = [];        // leaves with taxonomy numbers: their runs are Table II's rows
const records = [];      // everything received, in order
let state = fresh();
let applied = 0;         // records folded into `state` (live); the slider refolds from 0
let ended = false;
let scrubbing = false;
let dirty = true;
let treeScrolledAt = -Infinity;

function fresh() {
  return {
    t: 0, status: new Array(nodes.length).fill("idle"), last: new Array(nodes.length).fill(""),
    open: new Map(), runs: [],
    samples: new Map(), blackboard: [], logs: [], truth: null,
  };
}

function el(tag, attrs, text) {
  const e = tag.startsWith("svg:") ? document.createElementNS(SVG, tag.slice(4)) : document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}

// --- the fold ---------------------------------------------------------------------------------

function setTree(r) {
  nodes = r.nodes || [];
  byPath = new Map(nodes.map((n, i) => [n.path, i]));
  const hasChild = new Array(nodes.length).fill(false);
  nodes.forEach((n) => { if (n.parent !== null && n.parent !== undefined) hasChild[n.parent] = true; });
  tracked = nodes.map((n, i) => !hasChild[i] && Array.isArray(n.taxonomy) && n.taxonomy.length > 0);
  state = fresh();
  buildTree();
}

function closeRun(st, i, t, outcome) {
  const run = st.open.get(i);
  if (!run) return;
  st.open.delete(i);
  run.end = t;
  run.outcome = outcome;
}

function apply(st, r) {
  if (typeof r.time === "number" && r.time > st.t) st.t = r.time;
  const i = byPath.get(r.node);
  switch (r.event) {
    case "status": {
      if (i === undefined) return;
      st.status[i] = r.status;
      // What a node last finished with stays shown (faded) once it is back to idle.
      if (r.status === "success" || r.status === "failure") st.last[i] = r.status;
      else if (r.status === "running") st.last[i] = "";
      if (!tracked[i]) return;
      if (!st.open.has(i) && (r.status === "running" || r.status === "success" || r.status === "failure")) {
        const n = nodes[i];
        const run = { node: i, start: r.time, end: null, outcome: null, primitive: n.primitive,
          mode: n.mode || "-", arm: n.arm || "-", action: n.description || n.name || n.kind };
        st.open.set(i, run);
        st.runs.push(run);
      }
      if (r.status === "success" || r.status === "failure") closeRun(st, i, r.time, r.status);
      else if (r.status === "idle") closeRun(st, i, r.time, "halted");
      return;
    }
    case "halt":
      if (i === undefined) return;
      st.status[i] = "idle";
      if (tracked[i]) closeRun(st, i, r.time, "halted");
      return;
    case "log":
      st.logs.push(r);
      if (st.logs.length > 300) st.logs.shift();
      return;
    case "sample": {
      let s = st.samples.get(r.arm);
      if (!s) { s = { t: [], f: [], p: [] }; st.samples.set(r.arm, s); }
      s.t.push(r.time); s.f.push(r.force); s.p.push(r.position);
      return;
    }
    case "blackboard":
      st.blackboard = r.entries || [];
      return;
    case "truth":
      st.truth = r;
      return;
  }
}

function receive(r) {
  records.push(r);
  if (r.event === "tree") { setTree(r); applied = records.length; dirty = true; return; }
  if (!scrubbing) { apply(state, r); applied = records.length; dirty = true; }
}

// Refold up to time `t` (the slider).
function foldTo(t) {
  state = fresh();
  for (const r of records) {
    if (r.event === "tree") continue;
    if (typeof r.time === "number" && r.time > t) break;
    apply(state, r);
  }
  state.t = Math.min(t, lastTime());
  dirty = true;
}

function lastTime() {
  for (let k = records.length - 1; k >= 0; k--) if (typeof records[k].time === "number") return records[k].time;
  return 0;
}

// --- drawing ----------------------------------------------------------------------------------

function buildTree() {
  const box = $("tree");
  box.textContent = "";
  box.addEventListener("wheel", () => { treeScrolledAt = performance.now(); }, { passive: true });
  const depth = new Array(nodes.length).fill(0);
  nodes.forEach((n, i) => {
    if (n.parent !== null && n.parent !== undefined) depth[i] = depth[n.parent] + 1;
    const row = el("div", { class: "node", "data-path": n.path, "data-status": "idle", title: n.path });
    row.style.paddingLeft = (4 + depth[i] * 14) + "px";
    row.append(el("span", { class: "dot" }));
    const label = n.name && n.name !== n.kind ? n.name + " " : "";
    row.append(document.createTextNode(label));
    row.append(el("span", { class: "kind" }, n.kind));
    if (n.primitive) row.append(el("span", { class: "prim" }, n.primitive));
    box.append(row);
  });
}

function drawTree() {
  const rows = $("tree").children;
  let firstRunningLeaf = null;
  for (let i = 0; i < rows.length && i < state.status.length; i++) {
    if (rows[i].dataset.status !== state.status[i]) rows[i].dataset.status = state.status[i];
    if (rows[i].dataset.last !== state.last[i]) rows[i].dataset.last = state.last[i];
    if (firstRunningLeaf === null && tracked[i] && state.status[i] === "running") firstRunningLeaf = rows[i];
  }
  // Follow the running primitive, unless the person has scrolled the tree in the last 5 s.
  if (firstRunningLeaf && performance.now() - treeScrolledAt > 5000) {
    firstRunningLeaf.scrollIntoView({ block: "nearest" });
  }
  const root = state.status[0];
  const out = $("outcome");
  if (state.truth) {
    out.className = "outcome " + (state.truth.status === "success" ? "success" : "failure");
    out.textContent = "root " + (root === "idle" ? "finished" : root) + " · truth: " + truthText(state.truth);
  } else if (ended) {
    out.className = "outcome";
    out.textContent = "run ended";
  } else {
    out.textContent = "";
  }
}

function truthText(t) {
  if (t.inserted !== null && t.inserted !== undefined) {
    return "pin inserted in hole " + t.inserted + " (" + (t.depth_m * 1e3).toFixed(1) + " mm deep)";
  }
  return "not inserted" + (t.released ? "" : ", pin still held");
}

function drawCurrent() {
  const running = [...state.open.values()];
  const cur = $("current");
  if (running.length === 0) {
    cur.textContent = ended && !scrubbing ? "" : "no primitive running";
    cur.dataset.primitive = "";
    return;
  }
  cur.textContent = running.map((r) => r.arm + ": " + r.primitive + " — " + r.action).join("   ·   ");
  cur.dataset.primitive = running.map((r) => r.primitive).join(",");
}

function runsByLane() {
  const lanes = [];
  for (const r of state.runs) if (!lanes.includes(r.arm)) lanes.push(r.arm);
  return lanes;
}

function colour(run) {
  const n = parseInt(run.primitive, 10) || 0;
  return "hsl(" + ((n * 47) % 360) + ", 55%, " + (run.mode === "compliant" ? "80%" : "86%") + ")";
}

function drawTimeline() {
  const svg = $("timeline");
  const W = svg.clientWidth || 800, left = 60, right = 10;
  const lanes = runsByLane();
  const laneH = 56;
  const H = Math.max(60, 24 + lanes.length * laneH);
  svg.setAttribute("viewBox", "0 0 " + W + " " + H);
  svg.style.height = H + "px";
  svg.textContent = "";
  const span = Math.max(10, state.t);
  const sx = (W - left - right) / span;
  for (let s = 0; s <= span; s += span > 120 ? 20 : span > 40 ? 10 : 5) {
    const x = left + s * sx;
    svg.append(el("svg:line", { x1: x, x2: x, y1: 14, y2: H, stroke: "#eceef1" }));
    svg.append(el("svg:text", { x: x, y: 11, "text-anchor": "middle", fill: "#5f6b76" }, s + " s"));
  }
  lanes.forEach((lane, li) => {
    const y0 = 18 + li * laneH;
    svg.append(el("svg:text", { x: 4, y: y0 + laneH / 2 }, lane));
    // Overlapping runs of one arm (a guard beside the primitive it guards) stack in rows.
    const rowsEnd = [];
    const placed = [];
    for (const r of state.runs.filter((r) => r.arm === lane)) {
      const end = r.end === null ? state.t : r.end;
      let row = rowsEnd.findIndex((e) => e <= r.start);
      if (row < 0) { row = rowsEnd.length; rowsEnd.push(end); } else rowsEnd[row] = end;
      placed.push([r, row, end]);
    }
    const rowH = (laneH - 8) / Math.max(1, rowsEnd.length);
    for (const [r, row, end] of placed) {
      const x = left + r.start * sx, w = Math.max(2, (end - r.start) * sx);
      const y = y0 + row * rowH, h = rowH - 3;
      const g = el("svg:g", { class: "run", "data-primitive": r.primitive, "data-arm": r.arm, "data-outcome": r.outcome || "running" });
      g.append(el("svg:title", {}, r.primitive + " — " + r.action + " (" + r.start.toFixed(2) + "–" + end.toFixed(2) + " s, " + (r.outcome || "running") + ")"));
      const stroke = r.outcome === "failure" ? "#c62828" : r.outcome === null ? "#d99a00" : "#333";
      const rect = el("svg:rect", { x: x, y: y, width: w, height: h, rx: r.mode === "compliant" ? Math.min(w, h) / 2.5 : 0,
        fill: colour(r), stroke: stroke, "stroke-width": r.outcome === null || r.outcome === "failure" ? 2 : 1 });
      if (r.outcome === "halted") rect.setAttribute("stroke-dasharray", "4 2");
      g.append(rect);
      // A label only where it fits: never over its neighbours (the table below names every run).
      const label = r.primitive;
      if (label.length * 6.2 + 6 <= w && h >= 11) {
        g.append(el("svg:text", { x: x + w / 2, y: y + h / 2 + 4, "text-anchor": "middle" }, label));
      }
      svg.append(g);
    }
  });
}

function drawPlots() {
  for (const [id, key, scale, names] of [["force", "f", 1, ["Fx", "Fy", "Fz"]], ["position", "p", 1e3, ["x", "y", "z"]]]) {
    const box = $(id);
    const arms = [...state.samples.keys()];
    while (box.children.length > arms.length) box.lastChild.remove();
    arms.forEach((arm, k) => {
      let svg = box.children[k];
      if (!svg) { svg = el("svg:svg", { class: "plot" }); box.append(svg); }
      plot(svg, arm, state.samples.get(arm), key, scale, names);
    });
  }
}

const LINE_COLOURS = ["#d1495b", "#2e86ab", "#3c9d4e"];

function plot(svg, arm, s, key, scale, names) {
  const W = svg.clientWidth || 400, H = 120, left = 44, right = 8, top = 14, bottom = 16;
  svg.setAttribute("viewBox", "0 0 " + W + " " + H);
  svg.textContent = "";
  svg.dataset.arm = arm;
  svg.dataset.points = String(s.t.length);
  if (s.t.length === 0) return;
  let lo = Infinity, hi = -Infinity;
  for (const v of s[key]) for (const c of v) { const y = c * scale; if (y < lo) lo = y; if (y > hi) hi = y; }
  if (hi - lo < 1e-6) { hi += 1; lo -= 1; }
  const pad = (hi - lo) * 0.08; lo -= pad; hi += pad;
  const t0 = 0, t1 = Math.max(10, state.t);
  const X = (t) => left + (t - t0) / (t1 - t0) * (W - left - right);
  const Y = (y) => top + (hi - y) / (hi - lo) * (H - top - bottom);
  svg.append(el("svg:text", { x: left, y: 10 }, arm));
  svg.append(el("svg:text", { x: 2, y: Y(hi - pad) + 4 }, (hi - pad).toFixed(1)));
  svg.append(el("svg:text", { x: 2, y: Y(lo + pad) + 4 }, (lo + pad).toFixed(1)));
  if (lo < 0 && hi > 0) svg.append(el("svg:line", { x1: left, x2: W - right, y1: Y(0), y2: Y(0), stroke: "#ccc" }));
  for (let c = 0; c < 3; c++) {
    let d = "";
    for (let k = 0; k < s.t.length; k++) d += (k ? " " : "") + X(s.t[k]).toFixed(1) + "," + Y(s[key][k][c] * scale).toFixed(1);
    svg.append(el("svg:polyline", { points: d, fill: "none", stroke: LINE_COLOURS[c], "stroke-width": 1.2, class: "series", "data-series": names[c] }));
    svg.append(el("svg:text", { x: W - right - 70 + c * 24, y: 10, fill: LINE_COLOURS[c] }, names[c]));
  }
}

function drawTables() {
  const body = $("table2").tBodies[0];
  const runs = [...state.runs].sort((a, b) => a.start - b.start);
  while (body.rows.length > runs.length) body.deleteRow(-1);
  runs.forEach((r, k) => {
    const row = body.rows[k] || body.insertRow();
    const end = r.end === null ? "…" : r.end.toFixed(2);
    const cells = [r.start.toFixed(2), end, r.primitive, r.mode, r.arm, r.action + (r.outcome && r.outcome !== "success" ? " [" + r.outcome + "]" : "")];
    const text = cells.join("\u0001");
    if (row.dataset.text === text) return;
    row.dataset.text = text;
    row.className = r.outcome === null ? "open" : r.outcome === "failure" ? "failure" : "";
    row.textContent = "";
    cells.forEach((c, j) => row.append(el("td", j < 2 ? { class: "num" } : {}, c)));
  });
  // Live, the newest rows are the news: keep them in view unless the person scrolled up.
  const wrap = body.closest(".table-wrap");
  if (!scrubbing && wrap.scrollHeight - wrap.scrollTop - wrap.clientHeight < 60) wrap.scrollTop = wrap.scrollHeight;
  const bb = $("blackboard").tBodies[0];
  bb.textContent = "";
  for (const [k, ty, v] of state.blackboard) {
    const row = bb.insertRow();
    // Sub-tree scopes make long keys: the last two parts, the whole key on hover.
    const parts = k.split("/");
    const short = parts.length > 2 ? "…/" + parts.slice(-2).join("/") : k;
    row.append(el("td", { title: k }, short), el("td", {}, ty), el("td", {}, v === null ? "unset" : v));
  }
  const log = $("log");
  log.textContent = "";
  for (const l of state.logs.slice(-60)) {
    const who = l.node.split("/").pop();
    log.append(el("li", { class: l.level, title: l.node }, l.time.toFixed(2) + " s  " + who + ": " + l.message));
  }
  log.scrollTop = log.scrollHeight;
}

function render() {
  if (dirty) {
    dirty = false;
    $("clock").textContent = "t = " + state.t.toFixed(2) + " s";
    drawTree();
    drawCurrent();
    drawTimeline();
    drawPlots();
    drawTables();
    // Said only once the end has been drawn, so a reader of the page (the browser test) never
    // sees "ended" beside a stale picture.
    if (ended) document.body.dataset.ended = "true";
  }
  requestAnimationFrame(render);
}

// --- the stream and the slider ----------------------------------------------------------------

function startScrub() {
  const foot = $("scrub"), slider = $("slider");
  foot.hidden = false;
  slider.max = lastTime().toFixed(2);
  slider.value = slider.max;
  $("slider-time").textContent = Number(slider.value).toFixed(2) + " s";
  slider.addEventListener("input", () => {
    scrubbing = true;
    foldTo(Number(slider.value));
    $("slider-time").textContent = Number(slider.value).toFixed(2) + " s";
  });
  let timer = null;
  $("play").addEventListener("click", () => {
    if (timer) { clearInterval(timer); timer = null; $("play").textContent = "▶ play"; return; }
    if (Number(slider.value) >= Number(slider.max)) slider.value = 0;
    $("play").textContent = "❚❚ pause";
    let last = performance.now();
    timer = setInterval(() => {
      const now = performance.now();
      const t = Math.min(Number(slider.max), Number(slider.value) + (now - last) / 1000);
      last = now;
      slider.value = t;
      slider.dispatchEvent(new Event("input"));
      if (t >= Number(slider.max)) { clearInterval(timer); timer = null; $("play").textContent = "▶ play"; }
    }, 50);
  });
}

async function main() {
  try {
    const info = await (await fetch("/info")).json();
    $("mode").textContent = info.mode;
    if (info.title) { $("title").textContent = info.title; document.title = info.title + " — bt-run monitor"; }
  } catch (e) { /* the stream still works */ }
  const es = new EventSource("/events");
  es.onmessage = (m) => {
    let r;
    try { r = JSON.parse(m.data); } catch (e) { return; }
    receive(r);
  };
  es.addEventListener("end", () => {
    es.close();
    ended = true;
    dirty = true;
    startScrub();
  });
  requestAnimationFrame(render);
}

main();
