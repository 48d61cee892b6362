// Punctual fleet dashboard: reads /api/v1/events (Server-Sent Events; a snapshot first, then
// the latest state of each robot, environment and outcome) and draws the selected environment.
// Plain JavaScript, no framework. Every id shown comes from the network: it is only ever set
// as text (textContent, setAttribute), never as HTML.
"use strict";

const SVG = "http://www.w3.org/2000/svg";
const RISK_ORDER = { miss: 4, warning: 3, ok: 2, learning: 1, idle: 0 };
const RISK_LABEL = { miss: "MISS predicted", warning: "at risk (warning / P(miss))", ok: "on time",
  learning: "learning", idle: "idle" };
const STALE_MS = 30000;

const state = {
  environments: new Map(),  // id -> environment JSON (+ rate_history)
  robots: new Map(),        // robot id -> robot JSON
  outcomes: [],             // newest first
  counters: {},
  seq: 0,
  serverOffsetMs: 0,        // server clock - local clock
  selectedEnv: null,
  selectedRobot: null,
  expandedTask: null,
  maxOutcomes: 100,
};

const $ = (id) => document.getElementById(id);
function el(tag, attrs, text) {
  const e = document.createElement(tag);
  if (attrs) for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}
function sel(tag, attrs) {
  const e = document.createElementNS(SVG, tag);
  if (attrs) for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  return e;
}
const isNum = (v) => typeof v === "number" && isFinite(v);
const fmt = (v, d = 1) => (isNum(v) ? v.toFixed(d) : "–");
const pct = (v, d = 1) => (isNum(v) ? (100 * v).toFixed(d) + " %" : "n/a");
function secs(v) {
  if (!isNum(v)) return "–";
  if (Math.abs(v) < 600) return v.toFixed(1) + " s";
  const m = Math.floor(v / 60);
  return m + " m " + String(Math.round(v - 60 * m)).padStart(2, "0") + " s";
}
// Task ids often share a long prefix (a run stamp, the scenario): it is left out (shown in
// the column's title), and what remains keeps its distinctive end.
let idPrefix = "";
function commonPrefix(ids) {
  if (ids.length < 2) return "";
  let p = ids[0];
  for (const id of ids) { let i = 0; while (i < p.length && i < id.length && p[i] === id[i]) i++; p = p.slice(0, i); if (!p) break; }
  // Up to a separator, less one more segment (often the robot's name: "amr-17-000002").
  const sep = (str, end) => Math.max(str.lastIndexOf("-", end), str.lastIndexOf("_", end), str.lastIndexOf(".", end));
  const last = sep(p, p.length - 1);
  const cut = last > 0 ? sep(p, last - 1) : -1;
  return cut >= 5 ? p.slice(0, cut + 1) : "";
}
function shortId(id, keep = 18, prefix = idPrefix) {
  const rest = prefix && id.startsWith(prefix) ? id.slice(prefix.length) : id;
  return rest.length > keep + 2 ? "…" + rest.slice(-keep) : rest;
}
function idCell(id, keep, prefix) { const td = el("td", { class: "id" }, shortId(id, keep, prefix)); td.title = id; return td; }
// Colours from the style sheet, read once: getComputedStyle after a DOM change forces a style
// recalculation, which per robot and per row made the page fall behind at 200 robots.
const cssCache = new Map();
const cssVar = (name) => {
  if (!cssCache.has(name)) cssCache.set(name, getComputedStyle(document.documentElement).getPropertyValue(name).trim());
  return cssCache.get(name);
};
const riskColour = (risk) => cssVar("--" + (RISK_ORDER[risk] !== undefined ? risk : "idle"));

// ---- the model ----------------------------------------------------------------------------

function applySnapshot(s) {
  state.environments.clear();
  state.robots.clear();
  for (const e of s.environments) state.environments.set(e.id, e);
  for (const r of s.robots) state.robots.set(r.robot, r);
  state.outcomes = s.outcomes.slice();
  state.counters = s.counters || {};
  state.serverOffsetMs = s.server_time_ms - Date.now();
  for (const e of state.environments.values()) loadMap(e);
}

function applyEnvironment(e) {
  const old = state.environments.get(e.id);
  const history = old && old.rate_history ? old.rate_history : [];
  if (e.point) {
    const last = history[history.length - 1];
    if (!last || last[2] !== e.point[2]) history.push(e.point);
    if (history.length > 2000) history.splice(0, history.length - 2000);
  }
  e.rate_history = history;
  if (old && old.mapImage) { e.mapImage = old.mapImage; e.mapImageFor = old.mapImageFor; }
  state.environments.set(e.id, e);
  loadMap(e);
}

function applyOutcome(o) {
  state.outcomes = state.outcomes.filter((x) => x.task !== o.task);
  state.outcomes.unshift(o);
  if (state.outcomes.length > state.maxOutcomes) state.outcomes.length = state.maxOutcomes;
}

// The map image: the server's PGM (0 occupied, 205 unknown, 254 free) turned into a data URL.
function loadMap(e) {
  if (!e.map || e.mapImageFor === e.id || e.mapLoading) return;
  e.mapLoading = true;
  fetch("api/v1/maps/" + encodeURIComponent(e.id) + ".pgm").then((r) => {
    if (!r.ok) throw new Error("map " + r.status);
    return r.arrayBuffer();
  }).then((buf) => {
    const bytes = new Uint8Array(buf);
    let pos = 0;
    const token = () => {
      while (bytes[pos] === 32 || bytes[pos] === 10 || bytes[pos] === 13 || bytes[pos] === 9) pos++;
      let t = "";
      while (pos < bytes.length && bytes[pos] > 32) t += String.fromCharCode(bytes[pos++]);
      return t;
    };
    if (token() !== "P5") throw new Error("not P5");
    const w = +token(), h = +token();
    token();
    pos++;
    const canvas = document.createElement("canvas");
    canvas.width = w; canvas.height = h;
    const ctx = canvas.getContext("2d");
    const img = ctx.createImageData(w, h);
    const occ = hexRgb(cssVar("--occupied")), unk = hexRgb(cssVar("--unknown"));
    for (let i = 0; i < w * h; i++) {
      const v = bytes[pos + i];
      const c = v === 0 ? occ : (v === 205 ? unk : [255, 255, 255]);
      img.data[4 * i] = c[0]; img.data[4 * i + 1] = c[1]; img.data[4 * i + 2] = c[2]; img.data[4 * i + 3] = 255;
    }
    ctx.putImageData(img, 0, 0);
    const target = state.environments.get(e.id) || e;
    target.mapImage = canvas.toDataURL("image/png");
    target.mapImageFor = e.id;
    mapDirty = true;
  }).catch(() => {}).finally(() => { e.mapLoading = false; });
}
function hexRgb(h) {
  const m = /^#?([0-9a-f]{2})([0-9a-f]{2})([0-9a-f]{2})$/i.exec(h);
  return m ? [parseInt(m[1], 16), parseInt(m[2], 16), parseInt(m[3], 16)] : [80, 80, 80];
}

// ---- the event stream -----------------------------------------------------------------------

let mapDirty = true, tablesDirty = true, chartDirty = true, outcomesDirty = true, urgent = false;
const verdictOf = (r) => (r.task && r.task.prediction ? r.task.prediction.verdict : "");
function connect() {
  const source = new EventSource("api/v1/events");
  source.onopen = () => { const c = $("conn"); c.textContent = "live"; c.className = "conn conn-on"; };
  source.onerror = () => { const c = $("conn"); c.textContent = "reconnecting…"; c.className = "conn conn-off"; };
  const on = (type, fn) => source.addEventListener(type, (ev) => {
    state.seq = +ev.lastEventId || state.seq;
    fn(JSON.parse(ev.data));
  });
  on("snapshot", (s) => { applySnapshot(s); mapDirty = tablesDirty = chartDirty = outcomesDirty = true; rebuildMap = true; });
  on("robot", (r) => {
    const before = state.robots.get(r.robot);
    // A new verdict or risk is drawn at the next frame; other changes within 250 ms.
    if (!before || before.risk !== r.risk || verdictOf(before) !== verdictOf(r)) urgent = true;
    state.robots.set(r.robot, r); mapDirty = true; tablesDirty = true;
  });
  on("environment", (e) => { applyEnvironment(e); tablesDirty = chartDirty = true; });
  on("outcome", (o) => { applyOutcome(o); tablesDirty = outcomesDirty = true; });
  on("counters", (c) => { state.counters = c; tablesDirty = true; });
}

// ---- environment choice -------------------------------------------------------------------

function robotsOf(envId) {
  const out = [];
  for (const r of state.robots.values()) if ((r.environment || "") === envId) out.push(r);
  return out;
}
function environmentIds() {
  const ids = new Set(state.environments.keys());
  for (const r of state.robots.values()) ids.add(r.environment || "");
  return [...ids].sort((a, b) => robotsOf(b).length - robotsOf(a).length || a.localeCompare(b));
}
function renderTabs() {
  const ids = environmentIds();
  // The busiest environment, until the operator picks one.
  if (!state.envChosen || !ids.includes(state.selectedEnv)) {
    const busiest = ids.length ? ids[0] : null;
    if (busiest !== state.selectedEnv) { state.selectedEnv = busiest; rebuildMap = true; mapDirty = tablesDirty = chartDirty = true; }
  }
  const nav = $("env-tabs");
  const want = ids.join("\u0000") + "|" + state.selectedEnv;
  if (nav.dataset.key === want) return;
  nav.dataset.key = want;
  nav.replaceChildren();
  for (const id of ids) {
    const b = el("button", { type: "button" }, (id || "(environment not known yet)") + " · " + robotsOf(id).length);
    if (id === state.selectedEnv) b.className = "active";
    b.addEventListener("click", () => { state.selectedEnv = id; state.envChosen = true; rebuildMap = true; lastTabs = -1e9; mapDirty = tablesDirty = chartDirty = true; });
    nav.appendChild(b);
  }
}

// ---- figures ------------------------------------------------------------------------------

function renderFigures(env, robots) {
  const s = env && env.summary;
  const inFlight = robots.filter((r) => r.task);
  const miss = inFlight.filter((r) => r.risk === "miss").length;
  const warn = inFlight.filter((r) => r.risk === "warning").length;
  const figs = [
    ["Robots", robots.length, ""],
    ["Tasks in flight", inFlight.length, ""],
    ["MISS predicted", miss, miss ? "miss" : ""],
    ["At risk", warn, warn ? "warning" : ""],
    ["Correct (all)", s && s.judged ? pct(s.correct_rate) : "n/a", ""],
    ["Judged", s ? s.judged : 0, ""],
    ["Correct (last " + (env && env.window_size ? env.window_size : 50) + ")", env && isNum(env.window_rate) ? pct(env.window_rate) : "n/a", ""],
    ["Tasks done", s ? s.tasks_finished : 0, ""],
    ["Rejected input", (s ? s.rejected_messages : 0) + (state.counters.rejected_samples || 0),
      (s && s.rejected_messages) || state.counters.rejected_samples ? "bad" : ""],
    ["Abandoned", s ? s.abandoned : 0, s && s.abandoned ? "bad" : ""],
  ];
  const box = $("figures");
  box.replaceChildren();
  for (const [k, v, cls] of figs) {
    const d = el("div", { class: "fig " + cls });
    d.dataset.key = k;
    d.appendChild(el("div", { class: "v" }, String(v)));
    const label = el("div", { class: "k" }, k);
    if (k === "Rejected input") {
      label.title = "malformed or out-of-order input the service refused (its summaries)" +
        (state.counters.rejected_samples ? ", and DDS samples the dashboard could not read: " + state.counters.rejected_samples +
          (state.counters.last_rejected ? " (last: " + state.counters.last_rejected + ")" : "") : "");
    }
    d.appendChild(label);
    box.appendChild(d);
  }
}

// ---- the map ------------------------------------------------------------------------------

let rebuildMap = true;
const view = { x0: 0, y1: 0, w: 10, h: 10, zoom: 1, cx: null, cy: null };
const glyphs = new Map();  // robot id -> <g>

function worldBounds(env, robots) {
  if (env && env.map) {
    const m = env.map;
    return { x0: m.origin[0], y0: m.origin[1], x1: m.origin[0] + m.width * m.resolution, y1: m.origin[1] + m.height * m.resolution };
  }
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
  for (const r of robots) if (r.pose) { x0 = Math.min(x0, r.pose.x); x1 = Math.max(x1, r.pose.x); y0 = Math.min(y0, r.pose.y); y1 = Math.max(y1, r.pose.y); }
  if (!isFinite(x0)) return { x0: 0, y0: 0, x1: 20, y1: 12 };
  const pad = Math.max(2, 0.1 * Math.max(x1 - x0, y1 - y0));
  return { x0: x0 - pad, y0: y0 - pad, x1: x1 + pad, y1: y1 + pad };
}

function niceStep(span) {
  const raw = span / 5, p = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

function buildMap(env, robots) {
  const svg = $("map-bg");
  svg.replaceChildren();
  $("map").replaceChildren();
  glyphs.clear();
  const b = worldBounds(env, robots);
  view.x0 = b.x0; view.y1 = b.y1; view.w = b.x1 - b.x0; view.h = b.y1 - b.y0;
  const size = Math.max(view.w, view.h);
  view.robotR = Math.max(0.4, size / 110);
  view.font = Math.max(0.5, size / 58);
  setViewBox();
  const bg = sel("g", { class: "bg" });
  if (env && env.map && env.mapImage) {
    const img = sel("image", { x: 0, y: 0, width: view.w, height: view.h, preserveAspectRatio: "none" });
    img.setAttribute("href", env.mapImage);
    img.style.imageRendering = "pixelated";
    bg.appendChild(img);
  } else {
    bg.appendChild(sel("rect", { x: 0, y: 0, width: view.w, height: view.h, fill: "#fbfcfd", stroke: "#dde2e8", "stroke-width": size / 500 }));
    const step = niceStep(size);
    for (let x = Math.ceil(b.x0 / step) * step; x <= b.x1; x += step) bg.appendChild(sel("line", { x1: x - b.x0, x2: x - b.x0, y1: 0, y2: view.h, stroke: "#eef1f4", "stroke-width": size / 800 }));
    for (let y = Math.ceil(b.y0 / step) * step; y <= b.y1; y += step) bg.appendChild(sel("line", { y1: b.y1 - y, y2: b.y1 - y, x1: 0, x2: view.w, stroke: "#eef1f4", "stroke-width": size / 800 }));
  }
  svg.appendChild(bg);
  const stations = sel("g", { class: "stations" });
  const placed = [];  // label boxes drawn so far: a label that would overlap one is left out
  const fits = (x, y, w, h) => {
    for (const p of placed) if (x < p[0] + p[2] && p[0] < x + w && y < p[1] + p[3] && p[1] < y + h) return false;
    placed.push([x, y, w, h]);
    return true;
  };
  if (env && env.map) {
    const q = view.robotR * 0.7, fs = view.font * 0.8;
    // Every square first: a label may cover neither another station nor another label.
    for (const s of env.map.stations) placed.push([s.x - b.x0 - q, b.y1 - s.y - q, 2 * q, 2 * q]);
    for (const s of env.map.stations) {
      const sx = s.x - b.x0, sy = b.y1 - s.y;
      const g = sel("g", { class: "station", transform: `translate(${sx},${sy})` });
      g.appendChild(sel("rect", { x: -q, y: -q, width: 2 * q, height: 2 * q, rx: q * 0.2 }));
      const tw = s.name.length * fs * 0.58, th = fs * 1.05;
      // Right, above, below, left of the square: the first place that is free.
      const spots = [[q * 1.3, fs * 0.35, "start"], [0, -q - fs * 0.3, "middle"], [0, q + fs * 0.95, "middle"], [-q * 1.3, fs * 0.35, "end"]];
      for (const [dx, dy, anchor] of spots) {
        const x0 = anchor === "start" ? sx + dx : anchor === "end" ? sx + dx - tw : sx + dx - tw / 2;
        if (fits(x0, sy + dy - fs * 0.8, tw, th)) {
          const t = sel("text", { x: dx, y: dy, "font-size": fs, "text-anchor": anchor });
          t.textContent = s.name;
          g.appendChild(t);
          break;
        }
      }
      const title = sel("title"); title.textContent = "station " + s.name + " (" + s.x.toFixed(1) + ", " + s.y.toFixed(1) + ")";
      g.appendChild(title);
      stations.appendChild(g);
    }
  }
  svg.appendChild(stations);
  $("map").appendChild(sel("g", { class: "robots", id: "robots" }));
  // Scale bar, bottom left, in metres.
  const step = niceStep(view.w / 1.5) / 2;
  const sb = sel("g", { class: "scale", transform: `translate(0,${view.h + view.font * 1.9})` });
  const sw = size / 300;
  sb.appendChild(sel("line", { x1: 0, x2: step, y1: 0, y2: 0, "stroke-width": sw * 1.5 }));
  sb.appendChild(sel("line", { x1: 0, x2: 0, y1: -view.font * 0.4, y2: view.font * 0.2, "stroke-width": sw }));
  sb.appendChild(sel("line", { x1: step, x2: step, y1: -view.font * 0.4, y2: view.font * 0.2, "stroke-width": sw }));
  const st = sel("text", { x: step + view.font * 0.6, y: view.font * 0.3, "font-size": view.font * 0.85 });
  st.textContent = step + " m";
  sb.appendChild(st);
  svg.appendChild(sb);
  $("map-title").textContent = "Map · " + (env ? (env.id || "environment not known yet") : "");
}

function setViewBox() {
  // Whole map plus a band below it for the scale bar.
  const band = view.font * 2.4, fullH = view.h + band;
  const w = (view.w + view.font) / view.zoom, h = fullH / view.zoom;
  const cx = view.cx === null ? view.w / 2 : view.cx, cy = view.cy === null ? fullH / 2 : view.cy;
  for (const svg of [$("map-bg"), $("map")]) svg.setAttribute("viewBox", `${cx - w / 2} ${cy - h / 2} ${w} ${h}`);
}

function updateRobots(robots) {
  const layer = $("robots");
  if (!layer) return;
  const now = Date.now() + state.serverOffsetMs;
  const allLabels = $("all-labels").checked;
  const seen = new Set();
  // Draw at-risk robots last, on top.
  const sorted = robots.filter((r) => r.pose).sort((a, b) => RISK_ORDER[a.risk] - RISK_ORDER[b.risk]);
  let order = "";
  for (const r of sorted) order += r.robot + "\u0000";
  const reorder = order !== layer.dataset.order;  // moving nodes is costly: only when the order changes
  layer.dataset.order = order;
  for (const r of sorted) {
    seen.add(r.robot);
    let g = glyphs.get(r.robot);
    if (!g) {
      g = sel("g", { class: "robot" });
      g.dataset.robot = r.robot;
      const R = view.robotR;
      g.appendChild(sel("circle", { class: "ring", r: R * 1.7, fill: "none" }));
      g.appendChild(sel("circle", { class: "body", r: R }));
      g.appendChild(sel("path", { class: "nose", d: `M ${R * 0.95} 0 L ${-R * 0.35} ${R * 0.55} L ${-R * 0.35} ${-R * 0.55} Z` }));
      const t = sel("text", { x: R * 1.3, y: -R * 1.1, "font-size": view.font * 0.85 });
      g.appendChild(t);
      g.appendChild(sel("title"));
      g.addEventListener("click", () => { state.selectedRobot = state.selectedRobot === r.robot ? null : r.robot; tablesDirty = mapDirty = true; });
      glyphs.set(r.robot, g);
    }
    if (reorder || !g.parentNode) layer.appendChild(g);  // the riskiest on top
    const stale = now - r.seen_ms > STALE_MS;
    const label = allLabels || r.risk === "miss" || r.risk === "warning" || state.selectedRobot === r.robot;
    const t = r.task;
    const key = [r.pose.x, r.pose.y, r.pose.heading, r.risk, stale, label, state.selectedRobot === r.robot,
      t ? t.id + t.leg + t.p_miss + (t.prediction ? t.prediction.verdict : "") : ""].join("|");
    if (g.dataset.key === key) continue;  // unchanged: no DOM work
    g.dataset.key = key;
    const x = r.pose.x - view.x0, y = view.y1 - r.pose.y;
    const deg = -(r.pose.heading || 0) * 180 / Math.PI;
    g.setAttribute("transform", `translate(${x.toFixed(3)},${y.toFixed(3)})`);
    g.dataset.x = r.pose.x; g.dataset.y = r.pose.y; g.dataset.risk = r.risk;
    g.children[1].setAttribute("fill", riskColour(r.risk));
    g.children[2].setAttribute("transform", `rotate(${deg.toFixed(1)})`);
    g.classList.toggle("stale", stale);
    g.classList.toggle("selected", state.selectedRobot === r.robot);
    g.children[3].textContent = label ? r.robot : "";
    g.children[3].setAttribute("fill", r.risk === "miss" ? cssVar("--miss") : "#1d2530");
    g.lastChild.textContent = r.robot + (t ? " · " + t.id + " · " + t.leg + " · P(miss) " + pct(t.p_miss, 0) +
      (t.prediction ? " · " + t.prediction.verdict.toUpperCase() : "") : " · idle") + (stale ? " · no progress for " + Math.round((now - r.seen_ms) / 1000) + " s" : "");
  }
  for (const [id, g] of glyphs) if (!seen.has(id)) { g.remove(); glyphs.delete(id); }
}

function renderLegend() {
  const box = $("legend");
  if (box.childElementCount) return;
  for (const k of ["miss", "warning", "ok", "learning", "idle"]) {
    const s = el("span");
    const i = el("i"); i.style.background = riskColour(k);
    s.appendChild(i); s.appendChild(document.createTextNode(RISK_LABEL[k]));
    box.appendChild(s);
  }
  const st = el("span");
  const sq = el("i"); sq.style.background = "#1d2530"; sq.style.borderRadius = "1px";
  st.appendChild(sq); st.appendChild(document.createTextNode("station"));
  box.appendChild(st);
}

// Pan with the mouse, zoom with the wheel, double click resets.
function setupMapControls() {
  const svg = $("map");
  let drag = null;
  svg.addEventListener("wheel", (ev) => {
    ev.preventDefault();
    const pt = toWorld(ev);
    view.zoom = Math.min(20, Math.max(1, view.zoom * (ev.deltaY < 0 ? 1.25 : 0.8)));
    view.cx = pt.x; view.cy = pt.y;
    if (view.zoom === 1) view.cx = view.cy = null;
    setViewBox();
  }, { passive: false });
  svg.addEventListener("mousedown", (ev) => { drag = { x: ev.clientX, y: ev.clientY, cx: view.cx ?? view.w / 2, cy: view.cy ?? view.h / 2 }; });
  window.addEventListener("mouseup", () => { drag = null; });
  window.addEventListener("mousemove", (ev) => {
    if (!drag) return;
    const k = (view.w / view.zoom) / svg.clientWidth;
    view.cx = drag.cx - (ev.clientX - drag.x) * k; view.cy = drag.cy - (ev.clientY - drag.y) * k;
    setViewBox();
  });
  svg.addEventListener("dblclick", () => { view.zoom = 1; view.cx = view.cy = null; setViewBox(); });
}
function toWorld(ev) {
  const svg = $("map");
  const p = svg.createSVGPoint(); p.x = ev.clientX; p.y = ev.clientY;
  const q = p.matrixTransform(svg.getScreenCTM().inverse());
  return { x: q.x, y: q.y };
}

// ---- tasks in flight ----------------------------------------------------------------------

function formulaText(p) {
  if (!p) return "No prediction yet: it is made when the robot reaches its goal.";
  const left = `DL − CET = ${fmt(p.dl)} − ${fmt(p.cet)} = ${fmt(p.remaining)} s`;
  const right = `TAT − PAT + TAFO + TMO = ${fmt(p.tat)} − ${fmt(p.pat)} + ${fmt(p.tafo)} + ${fmt(p.tmo)} = ${fmt(p.estimated_return)} s`;
  let verdict;
  if (p.mode === "learning") verdict = `LEARNING: ${p.history_count} of ${p.min_history} records of the route`;
  else verdict = `${p.verdict.toUpperCase()} (slack ${isNum(p.slack) ? (p.slack >= 0 ? "+" : "") + p.slack.toFixed(1) : "n/a"} s)`;
  const extra = [];
  if (isNum(p.aux) && p.aux !== 0) extra.push(`TAFO includes the auxiliary correction ${fmt(p.aux, 2)} s (${p.criterion})`);
  if (p.reduced) extra.push("reduced form (3): no unknown obstacle on the way out");
  if (isNum(p.p_miss)) extra.push(`P(miss) ${pct(p.p_miss)}`);
  extra.push(`${p.history_count} records`);
  return `${left}  ≥  ${right}  →  ${verdict}. ` + extra.join("; ") + ".";
}

function verdictBadge(t) {
  const p = t.prediction;
  if (p && p.mode === "prediction") return el("span", { class: "badge " + (p.verdict === "miss" ? "b-miss" : "b-meet") }, p.verdict.toUpperCase());
  if (p) return el("span", { class: "badge b-learning" }, `LEARNING ${p.history_count}/${p.min_history}`);
  if (t.mode === "learning") return el("span", { class: "badge b-learning" }, `LEARNING ${t.history_count}/${t.min_history}`);
  return el("span", { class: "badge b-none" }, "before goal");
}

// Rows are kept per task and only their changed cells are rewritten, and moved only when the
// order changes: rebuilding 200 rows a few times a second kept the page's thread too busy.
const taskRows = new Map();  // task id -> { tr, cells, key }
let termsRow = null;

function taskRow(r) {
  const t = r.task;
  let row = taskRows.get(t.id);
  if (!row) {
    const tr = el("tr");
    const cells = [];
    for (let i = 0; i < 8; i++) {
      const td = el("td", i >= 3 && i <= 6 ? { class: "n" } : null);
      tr.appendChild(td);
      cells.push(td);
    }
    cells[1].className = "id";
    const id = t.id, robot = r.robot;
    tr.addEventListener("click", () => {
      state.expandedTask = state.expandedTask === id ? null : id;
      state.selectedRobot = state.expandedTask ? robot : null;
      tablesDirty = mapDirty = urgent = true;
    });
    row = { tr, cells, key: "" };
    taskRows.set(t.id, row);
  }
  const p = t.prediction;
  const key = [r.robot, r.risk, t.leg, t.elapsed_s, t.deadline_s, t.expected_total_s, t.sigma_s, t.p_miss, t.mode,
    t.history_count, p ? p.verdict + p.mode + p.slack : "", state.selectedRobot === r.robot].join("|");
  if (row.key === key) return row;
  row.key = key;
  const { tr, cells } = row;
  tr.className = "task r-" + r.risk + (state.selectedRobot === r.robot ? " selected" : "");
  tr.dataset.robot = r.robot; tr.dataset.task = t.id; tr.dataset.risk = r.risk;
  tr.dataset.verdict = p ? (p.mode === "prediction" ? p.verdict : "learning") : "none";
  cells[0].textContent = r.robot;
  cells[1].textContent = shortId(t.id); cells[1].title = t.id;
  cells[2].textContent = t.leg.replace("_", " ");
  cells[3].textContent = secs(t.elapsed_s);
  cells[4].textContent = secs(t.deadline_s);
  cells[5].textContent = secs(t.expected_total_s);
  cells[5].style.color = isNum(t.expected_total_s) && isNum(t.deadline_s) && t.expected_total_s > t.deadline_s ? cssVar("--miss") : "";
  cells[5].title = isNum(t.sigma_s) ? "± " + t.sigma_s.toFixed(1) + " s (1 sd)" : "";
  cells[6].replaceChildren(document.createTextNode(isNum(t.p_miss) ? (100 * t.p_miss).toFixed(0) + " %" : "–"));
  if (isNum(t.p_miss)) {
    const bar = el("span", { class: "pbar" }); const fill = el("b");
    fill.style.width = Math.round(100 * t.p_miss) + "%"; fill.style.background = riskColour(r.risk === "idle" ? "ok" : r.risk);
    bar.appendChild(fill); cells[6].appendChild(bar);
  }
  cells[7].replaceChildren(verdictBadge(t));
  cells[7].title = formulaText(p);
  return row;
}

function renderTasks(robots) {
  const filter = $("filter").value.trim().toLowerCase();
  const riskOnly = $("risk-only").checked;
  const rows = robots.filter((r) => r.task).filter((r) => !filter || r.robot.toLowerCase().includes(filter) || r.task.id.toLowerCase().includes(filter))
    .filter((r) => !riskOnly || r.risk === "miss" || r.risk === "warning");
  rows.sort((a, b) => RISK_ORDER[b.risk] - RISK_ORDER[a.risk] || (b.task.p_miss ?? -1) - (a.task.p_miss ?? -1) || a.robot.localeCompare(b.robot, undefined, { numeric: true }));
  const prefix = commonPrefix(robots.filter((r) => r.task).map((r) => r.task.id));
  if (prefix !== idPrefix) {
    idPrefix = prefix;
    for (const row of taskRows.values()) row.key = "";  // every id cell again
    const th = document.querySelector("#tasks th.task-col");
    th.title = prefix ? "every task id here starts with " + prefix + " (left out)" : "";
  }
  const tbody = $("tasks").tBodies[0];
  const wanted = [];
  for (const r of rows) {
    wanted.push(taskRow(r).tr);
    if (state.expandedTask === r.task.id) {
      if (!termsRow) { termsRow = el("tr", { class: "terms" }); termsRow.appendChild(el("td", { colspan: 8 })); }
      termsRow.firstChild.textContent = formulaText(r.task.prediction);
      wanted.push(termsRow);
    }
  }
  const keep = new Set(rows.map((r) => r.task.id));
  for (const [id, row] of taskRows) if (!keep.has(id)) { row.tr.remove(); taskRows.delete(id); }
  if (termsRow && !wanted.includes(termsRow)) termsRow.remove();
  for (let i = 0; i < wanted.length; i++) {
    if (tbody.children[i] !== wanted[i]) tbody.insertBefore(wanted[i], tbody.children[i] || null);
  }
  while (tbody.children.length > wanted.length) tbody.lastChild.remove();
  const total = robots.filter((r) => r.task).length;
  $("task-count").textContent = rows.length === total ? String(total) : rows.length + " of " + total;
}

// ---- outcomes -----------------------------------------------------------------------------

function renderOutcomes(envId) {
  const rows = state.outcomes.filter((o) => (o.environment || "") === envId);
  const prefix = commonPrefix(rows.map((o) => o.task));
  const th = document.querySelector("#outcomes th.task-col");
  th.title = prefix ? "every task id here starts with " + prefix + " (left out)" : "";
  const tbody = $("outcomes").tBodies[0];
  const frag = document.createDocumentFragment();
  for (const o of rows) {
    const tr = el("tr");
    tr.dataset.task = o.task;
    tr.appendChild(el("td", null, new Date(o.at_ms).toLocaleTimeString()));
    tr.appendChild(el("td", null, o.robot));
    tr.appendChild(idCell(o.task, 16, prefix));
    tr.appendChild(el("td", { class: "n" }, fmt(o.total_time_s) + " / " + fmt(o.deadline_s) + " s"));
    const met = el("td");
    met.appendChild(o.end !== "completed" ? el("span", { class: "b-none" }, o.end) : el("span", { class: o.deadline_met ? "b-met" : "b-missed" }, o.deadline_met ? "met" : "missed"));
    tr.appendChild(met);
    tr.appendChild(el("td", null, o.mode === "prediction" ? o.verdict.toUpperCase() : "learning"));
    const j = el("td");
    j.appendChild(o.judged ? el("span", { class: "badge " + (o.correct ? "b-right" : "b-wrong") }, o.correct ? "right" : "wrong") : el("span", { class: "b-none" }, "not judged"));
    tr.appendChild(j);
    frag.appendChild(tr);
  }
  tbody.replaceChildren(frag);
  $("outcome-count").textContent = rows.length ? String(rows.length) : "";
}

// ---- correct rate chart -------------------------------------------------------------------

function renderChart(env) {
  const svg = $("chart");
  const W = svg.clientWidth || 600, H = svg.clientHeight || 200;
  svg.setAttribute("viewBox", `0 0 ${W} ${H}`);
  svg.replaceChildren();
  const L = 44, R = 12, T = 10, B = 24;
  const pts = env && env.rate_history ? env.rate_history : [];
  const grid = sel("g", { class: "grid" }), axis = sel("g", { class: "axis" });
  for (const v of [0, 0.25, 0.5, 0.75, 1]) {
    const y = T + (1 - v) * (H - T - B);
    grid.appendChild(sel("line", { x1: L, x2: W - R, y1: y, y2: y }));
    const t = sel("text", { x: L - 6, y: y + 4, "text-anchor": "end" }); t.textContent = (100 * v) + " %";
    axis.appendChild(t);
  }
  svg.appendChild(grid); svg.appendChild(axis);
  const legend = $("chart-legend");
  if (!legend.childElementCount) {
    for (const [c, label] of [["#1d2530", "all judged tasks"], [cssVar("--learning"), "last 50 judged"]]) {
      const s = el("span"); const i = el("i", { class: "line" }); i.style.background = c;
      s.appendChild(i); s.appendChild(document.createTextNode(label)); legend.appendChild(s);
    }
  }
  if (pts.length < 1) {
    const t = sel("text", { x: W / 2, y: H / 2, "text-anchor": "middle", fill: "#65707e" });
    t.textContent = "n/a: no prediction judged yet";
    svg.appendChild(t);
    return;
  }
  const t0 = pts[0][0], t1 = Math.max(pts[pts.length - 1][0], t0 + 1000);
  const X = (t) => L + (t - t0) / (t1 - t0) * (W - L - R);
  const Y = (v) => T + (1 - v) * (H - T - B);
  for (const frac of [0, 0.5, 1]) {
    const t = t0 + frac * (t1 - t0);
    const tx = sel("text", { x: X(t), y: H - 6, "text-anchor": frac === 0 ? "start" : frac === 1 ? "end" : "middle" });
    tx.textContent = new Date(t).toLocaleTimeString();
    axis.appendChild(tx);
  }
  const line = (idx, colour, width) => {
    let d = "";
    for (const p of pts) if (isNum(p[idx])) d += (d ? " L " : "M ") + X(p[0]).toFixed(1) + " " + Y(p[idx]).toFixed(1);
    if (d) svg.appendChild(sel("path", { d, fill: "none", stroke: colour, "stroke-width": width, "stroke-linejoin": "round" }));
  };
  line(3, cssVar("--learning"), 1.5);
  line(1, "#1d2530", 2.2);
  const last = pts[pts.length - 1];
  const ly = Y(last[1]) < T + 16 ? Y(last[1]) + 16 : Y(last[1]) - 6;  // below the line near 100 %
  const lt = sel("text", { x: W - R, y: ly, "text-anchor": "end", "font-size": 12, "font-weight": 650, fill: "#1d2530" });
  lt.textContent = pct(last[1]) + " of " + last[2];
  svg.appendChild(lt);
}

// ---- the render loop ----------------------------------------------------------------------

let lastTables = 0, lastMap = 0, lastOutcomesEnv = null;
let lastTabs = -1e9, lastClock = "";
function frame(ts) {
  // Only what changed is touched: any DOM write costs a style and layout pass of the page.
  if (rebuildMap || ts - lastTabs > 500) {
    lastTabs = ts;
    renderTabs();
    const has = state.selectedEnv !== null;
    if ($("empty").hidden !== has) $("empty").hidden = has;
    if ($("env").hidden !== !has) $("env").hidden = !has;
  }
  const envId = state.selectedEnv;
  const hasAnything = envId !== null;
  if (hasAnything) {
    const env = state.environments.get(envId);
    const robots = robotsOf(envId);
    const mapKey = envId + "|" + (env && env.mapImage ? "img" : "") + "|" + (env && env.map ? env.map.stations.length : 0) +
      "|" + (env && env.map ? "" : robots.length);
    if (rebuildMap || $("map").dataset.key !== mapKey) {
      $("map").dataset.key = mapKey;
      buildMap(env, robots);
      rebuildMap = false; mapDirty = true;
    }
    // The map at most 5 times a second (progress comes a few times a second per robot).
    if (mapDirty && (urgent || ts - lastMap > 200)) { lastMap = ts; updateRobots(robots); mapDirty = false; }
    // Tables at most 2.5 times a second, at once when a verdict or a risk changed.
    if (tablesDirty && (urgent || ts - lastTables > 400)) {
      lastTables = ts; tablesDirty = false; urgent = false;
      renderFigures(env, robots);
      renderTasks(robots);
      if (outcomesDirty || envId !== lastOutcomesEnv) { renderOutcomes(envId); outcomesDirty = false; lastOutcomesEnv = envId; }
    }
    if (chartDirty) { renderChart(env); chartDirty = false; }
  }
  const clock = new Date(Date.now() + state.serverOffsetMs).toLocaleTimeString();
  if (clock !== lastClock) { lastClock = clock; $("clock").textContent = clock; }
  requestAnimationFrame(frame);
}

window.addEventListener("resize", () => { chartDirty = true; });
document.addEventListener("DOMContentLoaded", () => {
  renderLegend();
  setupMapControls();
  for (const id of ["filter", "risk-only", "all-labels"]) $(id).addEventListener("input", () => { tablesDirty = mapDirty = true; });
  connect();
  requestAnimationFrame(frame);
});
