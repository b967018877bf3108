// The planning page: set up a situation by dragging units on the map, ask the service
// for a plan (POST /plan), play it back, download it as JSON, GeoJSON or a UAV's
// ground-station file (QGroundControl .plan, MAVLink .waypoints). A plan can be paused
// at the slider's time and edited there (move a unit or the SAM), then re-planned from
// that mission state (POST /plan with `state`). In the `strike` family the package is
// edited here too — units added and removed, a preset size, the map's side — and the
// plan shows which fighter struck which SAM. Plain DOM and SVG, no libraries: the
// binary serves this file itself and the page must work offline.
"use strict";

const NS = "http://www.w3.org/2000/svg";
const PX = 640; // viewBox side
const M = 40; // margin, px
const COLOURS = { fighter: "#1f5fbf", jammer: "#2a9d3a", decoy: "#8a3fbf" };

const S = {
  scenarios: [],
  base: null, // the scenario description from GET /scenarios
  sc: null, // the same, with the package as edited (strike family)
  sit: null, // { uavs: [[x, y]], sams: [[x, y]] } in km
  plan: null, // the last POST /plan response
  planBody: null, // the request that produced it
  step: 0, // playback position (mission steps from t = 0)
  timer: null,
  // Re-planning: the mission state at the paused time ({ t_s, uavs, sams } as
  // POST /plan takes it; positions come from `sit`), or null to plan from t = 0.
  replan: null,
};

const $ = (id) => document.getElementById(id);
const strike = () => !!S.sc && S.sc.family === "strike";
// A unit's name, as the server's captions spell it: its role in the paper's scenarios,
// role and index in a package.
const unitName = (i) => (strike() ? `${S.sc.uavs[i].role} ${i}` : S.sc.uavs[i].role);
const samName = (j) => (S.sc.sams.length > 1 ? `SAM ${j}` : "SAM");
const k = () => (PX - 2 * M) / S.sc.map_size_km;
const px = (x) => M + x * k();
const py = (y) => M + (S.sc.map_size_km - y) * k();

function el(name, attrs, parent) {
  const e = document.createElementNS(NS, name);
  for (const [a, v] of Object.entries(attrs || {})) e.setAttribute(a, v);
  if (parent) parent.appendChild(e);
  return e;
}

function headers(json) {
  const h = {};
  if (json) h["Content-Type"] = "application/json";
  const t = $("token").value.trim();
  if (t) h.Authorization = "Bearer " + t;
  return h;
}

function showError(text) {
  const box = $("error");
  box.textContent = text;
  box.hidden = !text;
}

// A problem-details body (RFC 9457) as readable text.
function problemText(status, body) {
  if (!body || typeof body !== "object") return `HTTP ${status}`;
  const lines = [`${body.title || "Error"} (HTTP ${status}): ${body.detail || ""}`];
  for (const e of body.errors || []) lines.push(`• ${e.field}: ${e.message}`);
  return lines.join("\n");
}

async function call(url, body) {
  const r = await fetch(url, {
    method: body ? "POST" : "GET",
    headers: headers(!!body),
    body: body ? JSON.stringify(body) : undefined,
  });
  let parsed = null;
  try {
    parsed = await r.json();
  } catch (_) {
    parsed = null;
  }
  if (!r.ok) throw new Error(problemText(r.status, parsed));
  return parsed;
}

// ---- map drawing ----------------------------------------------------------------

function drawStatic() {
  const svg = $("map");
  svg.replaceChildren();
  const L = S.sc.map_size_km;
  const grid = el("g", { id: "grid" }, svg);
  // 10 km squares on the paper's map, coarser on a package's larger one.
  const step = L <= 100 ? 10 : L <= 250 ? 20 : 50;
  $("map").setAttribute("aria-label", `Mission map, ${L} by ${L} km`);
  for (let g = 0; g <= L + 1e-9; g += step) {
    el("line", { class: "grid", x1: px(g), y1: py(0), x2: px(g), y2: py(L) }, grid);
    el("line", { class: "grid", x1: px(0), y1: py(g), x2: px(L), y2: py(g) }, grid);
    el("text", { class: "axis-label", x: px(g), y: py(0) + 16, "text-anchor": "middle" }, grid).textContent = g;
    el("text", { class: "axis-label", x: px(0) - 6, y: py(g) + 4, "text-anchor": "end" }, grid).textContent = g;
  }
  el("rect", { x: M, y: M, width: PX - 2 * M, height: PX - 2 * M, fill: "none", stroke: "#444" }, grid);
  el("text", { class: "axis-label", x: PX / 2, y: PX - 6, "text-anchor": "middle" }, grid).textContent = "x (km, east)";
  const clip = el("clipPath", { id: "map-clip" }, el("defs", {}, svg));
  el("rect", { x: M, y: M, width: PX - 2 * M, height: PX - 2 * M }, clip);
  el("g", { id: "rings", "clip-path": "url(#map-clip)" }, svg);
  el("g", { id: "tracks" }, svg);
  el("g", { id: "event-marks" }, svg);
  const units = el("g", { id: "unit-layer" }, svg);
  S.sc.sams.forEach((_, j) => {
    const g = el("g", { class: "sam draggable", "data-kind": "sam", "data-index": j }, units);
    el("polygon", { points: "0,-10 -9,7 9,7", fill: "#d62728" }, g);
    el("text", { class: "unit-label", x: 11, y: 5, fill: "#d62728" }, g).textContent = samName(j);
    dragHandle(g, "sams", j);
  });
  S.sc.uavs.forEach((u, i) => {
    // The start (draggable) and, once planned, a marker that plays the track back.
    const g = el("g", { class: "unit draggable", "data-kind": "uav", "data-uav": i, "data-role": u.role }, units);
    el("circle", { r: 7, fill: COLOURS[u.role] || "#333", stroke: "#fff", "stroke-width": 1.5 }, g);
    el("text", { class: "unit-label", x: 9, y: 16, fill: COLOURS[u.role] || "#333" }, g).textContent = unitName(i);
    dragHandle(g, "uavs", i);
    const m = el("g", { class: "marker", "data-uav": i, visibility: "hidden" }, units);
    el("rect", { x: -5, y: -5, width: 10, height: 10, fill: COLOURS[u.role] || "#333", stroke: "#000", "stroke-width": 1 }, m);
  });
  drawUnitsTable();
  drawLegend();
}

// The map's key: a swatch per role in the package, the SAM rings.
function drawLegend() {
  const box = $("legend");
  const roles = [...new Set(S.sc.uavs.map((u) => u.role))];
  const items = roles.map((r) => [COLOURS[r], `${r}s`]).concat([["#d62728", "SAM range"], ["#ff7f0e", "SAM range, jammed"]]);
  box.replaceChildren(...items.map(([c, t]) => {
    const span = document.createElement("span");
    const sw = document.createElement("span");
    sw.className = "swatch";
    sw.style.background = c;
    span.append(sw, t);
    return span;
  }));
}

// ---- packages (strike family) ------------------------------------------------------

// A role's figures in the served package (its first unit of that role), else the
// family's defaults.
function roleSpec(role) {
  const u = S.base.uavs.find((u) => u.role === role);
  const range = { fighter: 30, jammer: 50, decoy: 0 }[role];
  return { role, max_speed_mps: u ? u.max_speed_mps : 250, range_km: u ? u.range_km : range };
}

function samSpec() {
  const s = S.base.sams[0];
  return { range_km: s.range_km, jammed_range_km: s.jammed_range_km };
}

// The nominal layout of a package of side L, as the server's Scenario::strike: UAVs
// spread north–south in the west (fighters at 20 % of the side, decoys 17.5 %, jammers
// 15 %), SAMs in the east, one column or two once there are more than four.
function packageLayout(f, j, d, n, L) {
  const spread = (i, m) => (L * (i + 1)) / (m + 1);
  const uavs = [];
  for (const [role, count, x] of [["fighter", f, 0.2], ["jammer", j, 0.15], ["decoy", d, 0.175]]) {
    for (let i = 0; i < count; i++) uavs.push({ role, at: [x * L, spread(i, count)] });
  }
  const columns = n > 4 ? 2 : 1;
  const sams = [];
  for (let s = 0; s < n; s++) {
    const c = s % columns;
    const row = Math.floor(s / columns);
    const inColumn = Math.floor((n + columns - 1 - c) / columns);
    const x = columns === 1 ? 0.7 : [0.575, 0.875][c];
    sams.push([x * L, (L * (row + 0.5)) / inColumn]);
  }
  return { uavs, sams };
}

// Makes the edited package the scenario the page plans: units with their roles and
// figures, where they start, the map's side.
function setPackage(uavs, sams, L) {
  S.sc.map_size_km = L;
  S.sc.uavs = uavs.map((u) => ({ ...roleSpec(u.role), nominal_start: { x_km: u.at[0], y_km: u.at[1] } }));
  S.sc.sams = sams.map((p) => ({ ...samSpec(), nominal_pos: { x_km: p[0], y_km: p[1] } }));
  S.sit = { uavs: uavs.map((u) => [...u.at]), sams: sams.map((p) => [...p]) };
  S.replan = null;
  $("map-size").value = L;
  showReplan();
  groundOptions();
  drawStatic();
  situationChanged();
}

function currentPackage() {
  return {
    uavs: S.sc.uavs.map((u, i) => ({ role: u.role, at: S.sit.uavs[i] })),
    sams: S.sit.sams.map((p) => [...p]),
  };
}

function applyPreset() {
  const v = $("preset").value;
  if (!v) return;
  const [f, j, d, n, L] = v.split(",").map(Number);
  const layout = packageLayout(f, j, d, n, L);
  setPackage(layout.uavs, layout.sams, L);
}

function addUnit(kind) {
  const p = currentPackage();
  const L = S.sc.map_size_km;
  if (kind === "sam") p.sams.push([0.7 * L, 0.5 * L]);
  else p.uavs.push({ role: kind, at: [0.15 * L, 0.5 * L] });
  $("preset").value = "";
  setPackage(p.uavs, p.sams, L);
}

function removeUnit(kind, i) {
  const p = currentPackage();
  p[kind].splice(i, 1);
  $("preset").value = "";
  setPackage(p.uavs, p.sams, S.sc.map_size_km);
}

function resizeMap() {
  const L = Number($("map-size").value);
  if (!Number.isFinite(L) || L <= 0) return;
  const p = currentPackage();
  const f = L / S.sc.map_size_km;
  p.uavs.forEach((u) => (u.at = [u.at[0] * f, u.at[1] * f]));
  p.sams = p.sams.map(([x, y]) => [x * f, y * f]);
  setPackage(p.uavs, p.sams, L);
}

function groundOptions() {
  $("ground-uav").replaceChildren(...S.sc.uavs.map((u, i) => {
    const o = document.createElement("option");
    o.value = strike() ? String(i) : u.role;
    o.textContent = `${i}: ${unitName(i)}`;
    return o;
  }));
}

// The step a plan starts at (0, or the elapsed steps of the state it re-planned).
function startStep(p) {
  return Math.round(p.start_t_s / p.dt_s);
}

function positionAt(i, step) {
  const pts = S.plan.trajectory[i].points;
  const p = pts[Math.max(0, Math.min(step - startStep(S.plan), pts.length - 1))];
  return [p.x_km, p.y_km];
}

// The mission state after `step` steps of the shown plan, as POST /plan's `state`
// takes it: where every unit is, the heading and speed each UAV flies (its last
// decision; at the plan's start, the state it started from), who is alive, and each
// SAM's re-engagement timer (from its last shot).
function stateAt(step) {
  const p = S.plan;
  const dt = p.dt_s;
  const first = startStep(p);
  const before = S.planBody && S.planBody.state; // the state this plan started from
  // A UAV's last command up to `step` (a lost UAV's is the one it was lost flying).
  const lastCommand = (i) => {
    for (let n = p.decisions.length - 1; n >= 0; n--) {
      const d = p.decisions[n];
      if (d.step > step) continue;
      const c = d.commands.find((c) => c.uav === i);
      if (c) return c;
    }
    return null;
  };
  const uavs = S.sc.uavs.map((u, i) => {
    const [x, y] = positionAt(i, step);
    const o = { position: { x_km: x, y_km: y }, alive: step < lostAt(i) && !(before && before.uavs[i].alive === false) };
    if (strike()) o.role = u.role;
    const c = lastCommand(i);
    if (c) {
      o.heading_math_rad = c.heading_math_rad;
      o.speed_mps = c.speed_mps;
    } else if (before) {
      for (const f of ["heading_math_rad", "heading_compass_deg", "speed_mps"]) {
        if (before.uavs[i][f] !== undefined) o[f] = before.uavs[i][f];
      }
    } else if (S.sc.flight) {
      // A plan from t = 0 starts every UAV toward its nearest SAM at the start speed.
      const near = S.sit.sams.reduce((a, b) => (Math.hypot(b[0] - x, b[1] - y) < Math.hypot(a[0] - x, a[1] - y) ? b : a));
      o.heading_math_rad = Math.atan2(near[1] - y, near[0] - x);
      o.speed_mps = S.sc.flight.start_speed_mps;
    }
    return o;
  });
  const reengage = Math.round(S.sc.reengage_s / dt);
  const sams = S.sc.sams.map((_, j) => {
    const alive = step < samDestroyedAt(j) && !(before && before.sams[j].alive === false);
    let cooldown = before ? Math.max(0, Math.round((before.sams[j].cooldown_s || 0) / dt) - (step - first)) : 0;
    for (const e of p.events) {
      if (e.kind === "sam_engaged" && e.sam === j && e.step <= step) cooldown = Math.max(0, reengage - (step - e.step));
    }
    const [x, y] = S.sit.sams[j];
    return { position: { x_km: x, y_km: y }, alive, cooldown_s: alive ? cooldown * dt : 0 };
  });
  const st = { t_s: step * dt, uavs, sams };
  if (strike() && S.sc.map_size_km !== 200) st.map_size_km = S.sc.map_size_km;
  return st;
}

function lostAt(i) {
  const e = S.plan.events.find((e) => e.kind === "uav_destroyed" && e.uav === i);
  return e ? e.step : Infinity;
}

function samDestroyedAt(j) {
  const e = S.plan.events.find((e) => e.kind === "sam_destroyed" && e.sam === j);
  return e ? e.step : Infinity;
}

function jammingAt(step) {
  // Jamming is on between a jamming_on event and the next jamming_off.
  let on = false;
  for (const e of S.plan ? S.plan.events : []) {
    if (e.step > step) break;
    if (e.kind === "jamming_on") on = true;
    if (e.kind === "jamming_off") on = false;
  }
  return on;
}

function drawDynamic() {
  const rings = $("rings");
  rings.replaceChildren();
  const planned = !!S.plan;
  S.sit.sams.forEach(([x, y], j) => {
    const spec = S.sc.sams[j];
    el("circle", { class: "ring sam-range", "data-ring": `sam${j}_range`, cx: px(x), cy: py(y), r: spec.range_km * k() }, rings);
    if (spec.jammed_range_km < spec.range_km) {
      const jam = el("circle", { class: "ring sam-jammed", "data-ring": `sam${j}_jammed_range`, cx: px(x), cy: py(y), r: spec.jammed_range_km * k() }, rings);
      if (planned && jammingAt(S.step)) jam.setAttribute("stroke-width", 3);
    }
    const g = document.querySelector(`.sam[data-index="${j}"]`);
    g.setAttribute("transform", `translate(${px(x)} ${py(y)})`);
    const dead = planned && S.step >= samDestroyedAt(j);
    g.querySelector("polygon").setAttribute("fill", dead ? "black" : "#d62728");
    g.setAttribute("data-destroyed", dead);
  });
  S.sit.uavs.forEach(([x, y], i) => {
    const spec = S.sc.uavs[i];
    const g = document.querySelector(`.unit[data-uav="${i}"]`);
    g.setAttribute("transform", `translate(${px(x)} ${py(y)})`);
    const m = document.querySelector(`.marker[data-uav="${i}"]`);
    let at = [x, y];
    if (planned) {
      at = positionAt(i, S.step);
      m.setAttribute("transform", `translate(${px(at[0]).toFixed(2)} ${py(at[1]).toFixed(2)})`);
      m.setAttribute("visibility", "visible");
      m.setAttribute("data-x-km", at[0].toFixed(3));
      m.setAttribute("data-y-km", at[1].toFixed(3));
      m.classList.toggle("dead", S.step >= lostAt(i));
    } else {
      m.setAttribute("visibility", "hidden");
    }
    if (spec.range_km > 0) {
      el("circle", { class: "ring unit-range", "data-ring": `uav${i}_${spec.role === "fighter" ? "attack" : "jam"}_range`,
        cx: px(at[0]), cy: py(at[1]), r: spec.range_km * k(), stroke: COLOURS[spec.role] }, rings);
    }
  });
  drawUnitsTable(true);
  drawPlayback();
}

function drawTracks() {
  const tracks = $("tracks");
  const marks = $("event-marks");
  tracks.replaceChildren();
  marks.replaceChildren();
  if (!S.plan) return;
  for (const t of S.plan.trajectory) {
    const pts = t.points.map((p) => `${px(p.x_km).toFixed(1)},${py(p.y_km).toFixed(1)}`).join(" ");
    el("polyline", { class: "track", "data-uav": t.uav, points: pts, stroke: COLOURS[t.role] || "#333" }, tracks);
  }
  // The milestones, where the server says they happened (every event carries x_km, y_km).
  for (const e of S.plan.events) {
    if (!e.milestone) continue;
    el("circle", { class: "event-mark", "data-kind": e.kind, cx: px(e.x_km), cy: py(e.y_km), r: 8 }, marks);
  }
}

// ---- side panel -----------------------------------------------------------------

function drawUnitsTable(valuesOnly) {
  const box = $("units");
  const rows = [
    ...S.sc.uavs.map((u, i) => [unitName(i), "uavs", i]),
    ...S.sc.sams.map((_, j) => [samName(j), "sams", j]),
  ];
  // A package keeps at least one fighter and one SAM.
  const removable = (kind, i) =>
    strike() && !S.replan && (kind === "sams" ? S.sc.sams.length > 1
      : S.sc.uavs[i].role !== "fighter" || S.sc.uavs.filter((u) => u.role === "fighter").length > 1);
  if (!valuesOnly || !box.querySelector("table")) {
    box.replaceChildren();
    const table = document.createElement("table");
    table.className = "units-table";
    table.innerHTML = "<thead><tr><th>unit</th><th>x km</th><th>y km</th></tr></thead>";
    const body = document.createElement("tbody");
    for (const [name, kind, i] of rows) {
      const tr = document.createElement("tr");
      const td = document.createElement("td");
      td.textContent = name;
      tr.appendChild(td);
      for (const c of [0, 1]) {
        const input = document.createElement("input");
        input.type = "number";
        input.step = "0.1";
        input.min = "0";
        input.max = String(S.sc.map_size_km);
        input.dataset.kind = kind;
        input.dataset.index = i;
        input.dataset.coord = c;
        input.addEventListener("change", () => {
          const v = Number(input.value);
          if (Number.isFinite(v)) {
            S.sit[kind][i][c] = v;
            situationChanged();
          }
        });
        const cell = document.createElement("td");
        cell.appendChild(input);
        tr.appendChild(cell);
      }
      const cell = document.createElement("td");
      if (removable(kind, i)) {
        const b = document.createElement("button");
        b.type = "button";
        b.className = "remove";
        b.title = `remove ${name}`;
        b.textContent = "×";
        b.addEventListener("click", () => removeUnit(kind, i));
        cell.appendChild(b);
      }
      tr.appendChild(cell);
      body.appendChild(tr);
    }
    table.appendChild(body);
    box.appendChild(table);
  }
  for (const input of box.querySelectorAll("input")) {
    if (document.activeElement === input) continue;
    input.value = S.sit[input.dataset.kind][input.dataset.index][input.dataset.coord].toFixed(2);
  }
}

function drawPlayback() {
  const slider = $("slider");
  const has = !!S.plan;
  slider.disabled = !has;
  $("play").disabled = !has;
  $("download-json").disabled = !has;
  $("download-geojson").disabled = !has;
  for (const id of ["download-qgc", "download-wpl", "ground-uav"]) $(id).disabled = !has;
  slider.min = has ? startStep(S.plan) : 0;
  slider.max = has ? S.plan.steps : 0;
  slider.value = S.step;
  $("pause-edit").disabled = !has || S.step >= S.plan.steps;
  const dt = has ? S.plan.dt_s : S.sc.dt_s;
  $("time").textContent = `t = ${(S.step * dt).toFixed(0)} s`;
  for (const li of $("events").children) {
    li.className = Number(li.dataset.step) <= S.step ? "past" : "future";
  }
}

// What the search did, and the success probability under uncertainty.
function showSearch(p) {
  const box = $("search-info");
  const s = p.search;
  const lines = [];
  if (!s.searched) {
    lines.push(`No search: the policy's rollout (${s.mode}).`);
  } else {
    const det = s.deterministic_outcome;
    const detText = det.caption;
    lines.push(`Search ${s.mode}: ${s.candidates} candidates in ${s.iterations} iterations, ` +
      `${s.succeeded} succeeded, ${s.compute_ms.toFixed(1)} ms` + (s.cut_short ? " (cut short by the step budget)" : "") + ".");
    lines.push(`The policy alone: ${detText} after ${s.deterministic_steps} steps` +
      (s.winner ? `; the plan is candidate ${s.winner.candidate} of iteration ${s.winner.iteration}.` : "; the plan is that rollout."));
  }
  const r = p.robustness;
  if (r) {
    const pct = (e) => `${(100 * e.success_probability).toFixed(1)} % (95 %: ${(100 * e.ci95_low).toFixed(1)}–${(100 * e.ci95_high).toFixed(1)} %)`;
    lines.push(`With positions uncertain (SAM σ ${r.sam_pos_std_km} km, UAV σ ${r.uav_pos_std_km} km, ${r.samples} samples): ` +
      `success ${pct(r.open_loop)} flying the plan as returned, ${pct(r.closed_loop)} with the policy closed-loop.`);
  }
  box.replaceChildren(...lines.map((t) => {
    const d = document.createElement("p");
    d.textContent = t;
    return d;
  }));
  box.dataset.searched = s.searched;
  if (r) box.dataset.probability = r.open_loop.success_probability;
}

function showPlan() {
  const p = S.plan;
  const out = $("outcome");
  const o = p.outcome;
  let text;
  const what = S.sc.sams.length > 1 ? "every SAM destroyed" : "SAM destroyed";
  if (o.status === "success") text = `Success: ${what} at t = ${p.mission_time_s} s (${p.steps} steps)`;
  else if (o.status === "truncated") text = `Truncated at the step cap (${p.steps} steps)`;
  else text = `${o.caption[0].toUpperCase()}${o.caption.slice(1)}${o.uav != null ? ` (${unitName(o.uav)})` : ""} at t = ${p.mission_time_s} s`;
  if (p.start_t_s > 0) text += ` — re-planned from t = ${p.start_t_s} s`;
  out.textContent = text;
  out.className = "outcome " + o.status;
  out.dataset.status = o.status;
  out.dataset.startTS = p.start_t_s;
  showSearch(p);
  const strikes = p.package ? p.package.strikes : [];
  $("allocation").hidden = !p.package;
  $("strikes").dataset.count = strikes.length;
  $("strikes").replaceChildren(...(strikes.length ? [] : [Object.assign(document.createElement("li"), { textContent: "none: no SAM struck", className: "none" })]), ...strikes.map((k) => {
    const li = document.createElement("li");
    li.dataset.sam = k.sam;
    li.dataset.uav = k.uav;
    li.textContent = `SAM ${k.sam} ← ${p.package.uavs[k.uav].name} at t = ${k.t_s} s`;
    return li;
  }));
  const list = $("events");
  list.replaceChildren();
  for (const e of p.events) {
    const li = document.createElement("li");
    li.dataset.step = e.step;
    li.dataset.kind = e.kind;
    li.textContent = `t = ${e.t_s} s — ${e.label}`;
    list.appendChild(li);
  }
}

function clearPlan() {
  stop();
  S.plan = null;
  S.planBody = null;
  S.step = 0;
  $("outcome").textContent = "";
  $("outcome").className = "outcome";
  $("search-info").replaceChildren();
  delete $("outcome").dataset.status;
  $("events").replaceChildren();
  $("strikes").replaceChildren();
  $("allocation").hidden = true;
  drawTracks();
}

function situationChanged() {
  clearPlan();
  showError("");
  drawDynamic();
}

// ---- dragging -------------------------------------------------------------------

function toKm(evt) {
  const svg = $("map");
  const pt = svg.createSVGPoint();
  pt.x = evt.clientX;
  pt.y = evt.clientY;
  const p = pt.matrixTransform(svg.getScreenCTM().inverse());
  const L = S.sc.map_size_km;
  const clamp = (v) => Math.min(L, Math.max(0, v));
  return [clamp((p.x - M) / k()), clamp(L - (p.y - M) / k())];
}

function dragHandle(node, kind, index) {
  node.addEventListener("pointerdown", (evt) => {
    evt.preventDefault();
    node.setPointerCapture(evt.pointerId);
    node.classList.add("dragging");
    const move = (e) => {
      const [x, y] = toKm(e);
      S.sit[kind][index] = [Math.round(x * 100) / 100, Math.round(y * 100) / 100];
      situationChanged();
    };
    const up = (e) => {
      node.releasePointerCapture(e.pointerId);
      node.classList.remove("dragging");
      node.removeEventListener("pointermove", move);
      node.removeEventListener("pointerup", up);
      node.removeEventListener("pointercancel", up);
    };
    node.addEventListener("pointermove", move);
    node.addEventListener("pointerup", up);
    node.addEventListener("pointercancel", up);
  });
}

// ---- actions --------------------------------------------------------------------

function requestBody() {
  const body = { scenario: S.sc.name };
  if (S.replan) {
    // The paused state, with the units where they are on the map now.
    const st = JSON.parse(JSON.stringify(S.replan));
    st.uavs.forEach((u, i) => (u.position = { x_km: S.sit.uavs[i][0], y_km: S.sit.uavs[i][1] }));
    st.sams.forEach((s, j) => (s.position = { x_km: S.sit.sams[j][0], y_km: S.sit.sams[j][1] }));
    body.state = st;
  } else {
    body.situation = {
      uavs: S.sit.uavs.map(([x, y], i) => (strike() ? { role: S.sc.uavs[i].role, x_km: x, y_km: y } : { x_km: x, y_km: y })),
      sams: S.sit.sams.map(([x, y]) => ({ x_km: x, y_km: y })),
    };
    if (strike() && S.sc.map_size_km !== 200) body.situation.map_size_km = S.sc.map_size_km;
  }
  const cap = Number($("max-steps").value);
  if ($("max-steps").value !== "" && Number.isFinite(cap)) body.max_steps = cap;
  // The safety buffer (0 is no buffer: the same plan and plan id); the server names a
  // value out of range.
  if ($("clearance").value !== "") body.clearance_km = Number($("clearance").value);
  body.search = { mode: $("search-mode").value };
  if ($("uncertain").checked) {
    body.uncertainty = {
      sam_pos_std_km: Number($("sam-std").value),
      uav_pos_std_km: Number($("uav-std").value),
      samples: Number($("samples").value),
    };
  }
  return body;
}

async function doPlan() {
  showError("");
  const body = requestBody();
  $("plan").disabled = true;
  try {
    const plan = await call("/plan", body);
    clearPlan();
    S.plan = plan;
    S.planBody = body;
    S.step = startStep(plan);
    showPlan();
    drawTracks();
    drawDynamic();
  } catch (err) {
    clearPlan();
    drawDynamic();
    showError(err.message);
  } finally {
    $("plan").disabled = false;
  }
}

function stop() {
  if (S.timer) clearInterval(S.timer);
  S.timer = null;
  $("play").textContent = "▶ Play";
}

// Pause the plan at the slider's time and edit the mission from there: the units move
// to where they are then, and Plan re-plans the rest from that state.
function pauseAndEdit() {
  if (!S.plan) return;
  stop();
  const st = stateAt(S.step);
  S.replan = st;
  S.sit = {
    uavs: st.uavs.map((u) => [u.position.x_km, u.position.y_km]),
    sams: st.sams.map((s) => [s.position.x_km, s.position.y_km]),
  };
  showReplan();
  situationChanged();
  // Rebuilt: a package's units cannot be removed from a mission under way.
  drawUnitsTable();
}

function showReplan() {
  const info = $("replan-info");
  if (S.replan) {
    info.textContent = `Editing the mission at t = ${S.replan.t_s} s: move a unit or the SAM, then re-plan the rest.`;
    info.dataset.tS = S.replan.t_s;
    $("plan").textContent = `Re-plan from t = ${S.replan.t_s} s`;
  } else {
    info.textContent = "";
    delete info.dataset.tS;
    $("plan").textContent = "Plan";
  }
  info.hidden = !S.replan;
}

function play() {
  if (S.timer) return stop();
  if (S.step >= S.plan.steps) S.step = startStep(S.plan);
  $("play").textContent = "❚❚ Pause";
  S.timer = setInterval(() => {
    if (!S.plan || S.step >= S.plan.steps) return stop();
    S.step += 1;
    drawDynamic();
  }, 60);
}

function download(name, data, type) {
  const url = URL.createObjectURL(new Blob([data], { type }));
  const a = document.createElement("a");
  a.href = url;
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

// The plan's request placed on the Earth and the clock: the origin, the start time
// and the altitude from the form (the server checks them and names what is wrong).
function geoBody() {
  const body = { ...S.planBody, origin: { lat_deg: Number($("lat").value), lon_deg: Number($("lon").value) } };
  const start = $("start-time").value.trim();
  if (start) body.start_time = start;
  body.altitude_m = Number($("altitude").value);
  return body;
}

// One UAV's ground-station file (format "qgc" or "wpl"), saved under the name the
// server gives it.
async function downloadGround(format) {
  showError("");
  const uav = $("ground-uav").value;
  let url = `/plan?format=${format}&uav=${encodeURIComponent(uav)}`;
  if (format === "qgc") url += `&firmware=${$("firmware").value}`;
  try {
    const r = await fetch(url, { method: "POST", headers: headers(true), body: JSON.stringify(geoBody()) });
    if (!r.ok) {
      let parsed = null;
      try { parsed = await r.json(); } catch (_) { parsed = null; }
      throw new Error(problemText(r.status, parsed));
    }
    const name = /filename="([^"]+)"/.exec(r.headers.get("content-disposition") || "");
    const ext = format === "qgc" ? "plan" : "waypoints";
    download(name ? name[1] : `plan-${S.plan.plan_id}-uav${uav}.${ext}`, await r.text(),
      r.headers.get("content-type") || "text/plain");
  } catch (err) {
    showError(err.message);
  }
}

async function downloadGeoJson() {
  showError("");
  const body = geoBody();
  try {
    const geo = await call("/plan?format=geojson", body);
    download(`plan-${S.plan.plan_id}.geojson`, JSON.stringify(geo, null, 2), "application/geo+json");
  } catch (err) {
    showError(err.message);
  }
}

function selectScenario(name) {
  S.base = S.scenarios.find((s) => s.name === name);
  S.sc = JSON.parse(JSON.stringify(S.base));
  $("package").hidden = !strike();
  if (strike()) {
    const l = S.sc.limits;
    $("package-limits").textContent = `This server plans 1–${l.fighters} fighters, 0–${l.jammers} jammers, ` +
      `0–${l.decoys} decoys against 1–${l.sams} SAMs, on a map of ${l.min_map_size_km}–${l.max_map_size_km} km.`;
    $("map-size").value = S.sc.map_size_km;
    $("preset").value = "";
  }
  groundOptions();
  S.sit = {
    uavs: S.sc.uavs.map((u) => [u.nominal_start.x_km, u.nominal_start.y_km]),
    sams: S.sc.sams.map((s) => [s.nominal_pos.x_km, s.nominal_pos.y_km]),
  };
  $("max-steps").value = S.sc.max_steps;
  S.replan = null;
  showReplan();
  drawStatic();
  clearPlan();
  showError("");
  drawDynamic();
}

async function loadScenarios() {
  try {
    const list = await call("/scenarios");
    S.scenarios = list.scenarios;
    const sel = $("scenario");
    sel.replaceChildren();
    for (const s of S.scenarios) {
      const o = document.createElement("option");
      o.value = s.name;
      o.textContent = s.name;
      sel.appendChild(o);
    }
    if (S.scenarios.length) selectScenario(S.scenarios[0].name);
    document.body.dataset.ready = "true";
  } catch (err) {
    showError(err.message + "\n(Give the bearer token under ‘Authentication’ if the server asks for one.)");
  }
}

window.addEventListener("DOMContentLoaded", () => {
  $("scenario").addEventListener("change", (e) => selectScenario(e.target.value));
  $("preset").addEventListener("change", applyPreset);
  $("map-size").addEventListener("change", resizeMap);
  for (const b of document.querySelectorAll("[data-add]")) b.addEventListener("click", () => addUnit(b.dataset.add));
  $("plan").addEventListener("click", doPlan);
  $("reset").addEventListener("click", () => S.sc && selectScenario(S.sc.name));
  $("play").addEventListener("click", play);
  $("pause-edit").addEventListener("click", pauseAndEdit);
  $("slider").addEventListener("input", (e) => {
    stop();
    S.step = Number(e.target.value);
    drawDynamic();
  });
  $("download-json").addEventListener("click", () =>
    download(`plan-${S.plan.plan_id}.json`, JSON.stringify(S.plan, null, 2), "application/json"));
  $("download-geojson").addEventListener("click", downloadGeoJson);
  $("download-qgc").addEventListener("click", () => downloadGround("qgc"));
  $("download-wpl").addEventListener("click", () => downloadGround("wpl"));
  $("token").addEventListener("change", loadScenarios);
  loadScenarios();
});
