// hexdesign explorer: the page. It edits the problem mapping, sends it to the server
// (which computes everything with the hexdesign library) and draws the answers:
// the (R1, r1) plane in SVG, the robot in a canvas with a small orthographic projection.
// No third-party code; works offline.
"use strict";

const LEG_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
  "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"];
const KIND_SHAPES = { length: "circle", joints: "square", interference: "diamond", window: "dot" };
const KIND_UNITS = { length: "length", joints: "deg", interference: "length", singularity: "" };
const KNOWN_KEYS = new Set(["name", "units", "euler", "legs", "trajectories", "joints", "interference", "window"]);
const NUMBER_RE = /^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/;
const SVGNS = "http://www.w3.org/2000/svg";
const DETAILS_DELAY_MS = 120;  // the design is asked for once edits pause this long

const S = {
  problem: null,          // the edited problem mapping (numbers typed badly stay strings)
  pyramids: {},           // path -> the pyramid's normals before any tilt
  tilts: {},              // path -> tilt in degrees
  kinds: {},              // kind -> on/off (only the switchable kinds present)
  tolerance: 1e-5,
  client: Math.random().toString(36).slice(2) + Date.now().toString(36),
  gen: 0,                 // edit counter: the generation of region/details requests
  checkGen: 0,
  aborts: {},             // channel -> AbortController of the request in flight
  detailsTimer: null,     // the pending request for the design (see requestRegion)
  region: null, details: null, check: null,
  selected: null,         // [R1, r1] of the design inspected
  view: null, userView: false,
  fields: new Map(),      // path string -> element (inputs and containers), for errors
  numeric: new Set(),     // paths of number fields (a field cleared by the user stays one)
  pose: { trajectory: 0, s: 0, playing: false, az: -0.9, el: 0.45 },
  initial: null,
};
// Hooks for the tests and the benchmark (read only).
window.__explore = { S, drawn: { gen: -1, t: 0 }, detailsDrawn: { gen: -1, t: 0 }, checked: 0, drawLog: [] };

// ------------------------------------------------------------------ small helpers

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") e.className = v;
    else if (k === "text") e.textContent = v;
    else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
    else if (v !== undefined && v !== null && v !== false) e.setAttribute(k, v === true ? "" : v);
  }
  for (const c of children) if (c !== null && c !== undefined) e.append(c);
  return e;
}
function svg(tag, attrs = {}) {
  const e = document.createElementNS(SVGNS, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  return e;
}
function fmt(x, digits = 4) {
  if (x === null || x === undefined) return "-";
  if (typeof x !== "number") return String(x);
  if (!isFinite(x)) return x > 0 ? "inf" : "-inf";
  if (x === 0) return "0";
  const a = Math.abs(x);
  if (a >= 1e6 || a < 1e-4) return x.toExponential(digits - 1);
  return Number(x.toPrecision(digits)).toString();
}
function pathText(path) {  // as hexdesign's ProblemError.location: legs[2].rho_max
  let out = "";
  for (const p of path) out += typeof p === "number" ? `[${p}]` : (out ? "." : "") + p;
  return out;
}
function getAt(path) {
  let v = S.problem;
  for (const p of path) { if (v === null || v === undefined) return undefined; v = v[p]; }
  return v;
}
function setAt(path, value) {
  let v = S.problem;
  for (const p of path.slice(0, -1)) v = v[p];
  v[path[path.length - 1]] = value;
}
function parseNumber(text) {
  const t = text.trim();
  return NUMBER_RE.test(t) && isFinite(Number(t)) ? Number(t) : text;
}
function clone(x) { return JSON.parse(JSON.stringify(x)); }
// The problem's length unit (its `units:`): as the server read it for what it computed
// (the plane), else as edited (the controls); "length units" without one.
function lengthUnit({ computed = true } = {}) {
  const u = computed && S.region ? S.region.units : S.problem && S.problem.units;
  return typeof u === "string" && u.trim() ? u.trim() : "length units";
}

// ------------------------------------------------------------------ requests

async function post(channel, url, body) {
  if (S.aborts[channel]) S.aborts[channel].abort();
  const ctrl = new AbortController();
  S.aborts[channel] = ctrl;
  try {
    const res = await fetch(url, {
      method: "POST", headers: { "Content-Type": "application/json" },
      body: JSON.stringify(body), signal: ctrl.signal,
    });
    const type = res.headers.get("content-type") || "";
    const data = type.startsWith("application/json") ? await res.json() : await res.text();
    return { status: res.status, data, headers: res.headers };
  } catch (err) {
    if (err.name === "AbortError") return null;
    return { status: 0, data: { error: { message: `no answer from the server: ${err.message}`, location: "" } } };
  } finally {
    if (S.aborts[channel] === ctrl) delete S.aborts[channel];
  }
}

function requestBody(extra = {}) {
  return Object.assign({ problem: S.problem, kinds: S.kinds, tolerance: S.tolerance, client: S.client }, extra);
}

function edited() {
  S.gen += 1;
  window.__explore.lastInput = { gen: S.gen, t: performance.now() };
  requestRegion(S.gen);
}

function busy(on) { document.getElementById("busy").hidden = !on; }

async function requestRegion(gen) {
  const body = requestBody({ generation: gen });
  busy(true);
  const res = await post("region", "/api/region", body);
  if (!res || gen !== S.gen || res.status === 409) return;
  if (res.status !== 200) { busy(false); showError(res.data.error); return; }
  clearErrors();
  S.region = res.data;
  drawRegion();
  afterPaint(() => {
    window.__explore.drawn = { gen, t: performance.now() };
    window.__explore.drawLog.push(gen);
    if (window.__explore.drawLog.length > 100) window.__explore.drawLog.shift();
  });
  if (S.selected) requestCheck(S.selected[0], S.selected[1], { keepPose: true });
  // The design (a search of about half a second) is a second request: it never delays
  // this redraw, and while a slider moves only the last stop asks for it.
  clearTimeout(S.detailsTimer);
  S.detailsTimer = setTimeout(() => requestDetails(gen, body), DETAILS_DELAY_MS);
}

async function requestDetails(gen, body) {
  const res = await post("details", "/api/details", body);
  if (!res || gen !== S.gen || res.status === 409) return;
  busy(false);
  if (res.status !== 200) { showError(res.data.error); return; }
  S.details = res.data;
  drawDetails();
  afterPaint(() => { window.__explore.detailsDrawn = { gen, t: performance.now() }; });
}

async function requestCheck(R1, r1, { keepPose = false } = {}) {
  S.selected = [R1, r1];
  S.checkGen += 1;
  const gen = S.checkGen;
  drawOverlay();
  const res = await post("check", "/api/check", requestBody({ R1, r1, generation: gen }));
  if (!res || gen !== S.checkGen || res.status === 409) return;
  if (res.status !== 200) { showError(res.data.error); return; }
  S.check = res.data;
  drawVerdict(keepPose);
  window.__explore.checked += 1;
}

function afterPaint(fn) {  // after the next frame is painted
  requestAnimationFrame(() => setTimeout(fn, 0));
}

// ------------------------------------------------------------------ inline errors

function clearErrors() {
  document.querySelectorAll(".field-error").forEach((e) => e.remove());
  document.querySelectorAll(".input-invalid").forEach((e) => e.classList.remove("input-invalid"));
  const banner = document.getElementById("banner");
  banner.hidden = true;
  document.getElementById("plane").classList.remove("stale");
}

function showError(error) {
  clearErrors();
  error = error || { message: "unknown error", location: "" };
  const loc = error.location || "";
  let target = S.fields.get(loc);
  if (!target && loc) {  // the nearest field inside, or the nearest container outside
    for (const [p, e] of S.fields) if (p.startsWith(loc + ".") || p.startsWith(loc + "[")) { target = e; break; }
    let probe = loc;
    while (!target && probe) {
      probe = probe.replace(/(\.[^.[\]]+|\[\d+\])$/, "");
      if (probe === loc) break;
      target = S.fields.get(probe);
    }
  }
  const message = loc ? `${loc}: ${error.message}` : error.message;
  if (target) {
    if (target.tagName === "INPUT") target.classList.add("input-invalid");
    const note = el("div", { class: "field-error", role: "alert", "data-for": loc, text: error.message });
    if (target.tagName === "INPUT") target.insertAdjacentElement("afterend", note);
    else target.append(note);
  }
  const banner = document.getElementById("banner");
  banner.textContent = `Not recomputed: ${message}. The plane shows the last valid problem.`;
  banner.hidden = false;
  document.getElementById("plane").classList.add("stale");
}

// ------------------------------------------------------------------ controls

function numberInput(path, { cls = "num", onchange = null } = {}) {
  const value = getAt(path);
  const input = el("input", {
    class: cls, type: "text", inputmode: "decimal", spellcheck: "false",
    value: value === undefined || value === null ? "" : String(value), "data-path": pathText(path),
    "aria-label": pathText(path),
  });
  input.addEventListener("input", () => {
    setAt(path, parseNumber(input.value));
    if (onchange) onchange();
    edited();
  });
  S.fields.set(pathText(path), input);
  S.numeric.add(pathText(path));
  return input;
}

function textInput(path) {
  const input = el("input", { class: "txt", type: "text", value: getAt(path) ?? "", "data-path": pathText(path), "aria-label": pathText(path) });
  input.addEventListener("input", () => { setAt(path, input.value); edited(); });
  S.fields.set(pathText(path), input);
  return input;
}

function section(title, open = true) {
  const d = el("details", { class: "section" }, el("summary", { text: title }));
  d.open = open;
  return d;
}

function buildControls() {
  const box = document.getElementById("controls");
  const scroll = box.scrollTop;
  box.replaceChildren();
  S.fields = new Map();
  const p = S.problem;
  document.getElementById("problem-name").textContent = p.name || S.initial.source;

  const head = section("Problem");
  head.append(el("div", { class: "row" }, el("span", { class: "label", text: "name" }), textInput(["name"])));
  head.append(el("div", { class: "row" }, el("span", { class: "label", text: "units" }), textInput(["units"])));
  head.append(el("div", { class: "row" }, el("span", { class: "label", text: "Euler angles" }), textInput(["euler"])));
  head.append(el("div", { class: "hint", text: "orientations are [psi, theta, phi] in degrees, read with this scipy sequence" }));
  box.append(head);

  box.append(strokesSection());
  box.append(jointsSection());
  box.append(motionsSection());
  for (const key of Object.keys(p)) {
    if (KNOWN_KEYS.has(key)) continue;  // e.g. workspaces: shown generically
    const sec = section(key.replace(/_/g, " "));
    sec.append(generic(p[key], [key]));
    box.append(sec);
  }
  box.append(computationSection());
  box.scrollTop = scroll;
}

function strokesSection() {
  const sec = section("Strokes");
  const legs = S.problem.legs;
  sec.append(el("div", { class: "hint", text: `leg lengths rho_min to rho_max (${lengthUnit({ computed: false })}); the sliders set every leg` }));
  for (const key of ["rho_min", "rho_max"]) {
    const values = legs.map((l) => Number(l[key])).filter(isFinite);
    const top = Math.max(10, ...legs.map((l) => Number(l.rho_max)).filter(isFinite)) * 2;
    const current = values.length ? values.reduce((a, b) => a + b, 0) / values.length : 0;
    const slider = el("input", { type: "range", min: "0", max: String(Math.ceil(top)), step: "0.1", value: String(current), id: `all-${key}`, "aria-label": `${key} of every leg` });
    const shown = el("span", { class: "muted", text: fmt(current) });
    slider.addEventListener("input", () => {
      const v = Number(slider.value);
      shown.textContent = fmt(v);
      legs.forEach((l, i) => {
        l[key] = v;
        const input = S.fields.get(pathText(["legs", i, key]));
        if (input) input.value = String(v);
      });
      edited();
    });
    sec.append(el("div", { class: "row slider-row" }, el("span", { class: "label", text: `${key} (all)` }), slider, shown));
  }
  const table = el("table", { class: "legs" });
  table.append(el("tr", {}, el("th", { text: "leg" }), el("th", { text: "alpha°" }), el("th", { text: "beta°" }), el("th", { text: "rho_min" }), el("th", { text: "rho_max" })));
  legs.forEach((leg, i) => {
    const row = el("tr", { "data-path": pathText(["legs", i]) },
      el("td", {}, el("span", { class: "swatch", style: `background:${LEG_COLOURS[i % 10]}` }), String(i + 1)));
    for (const key of ["alpha", "beta", "rho_min", "rho_max"]) row.append(el("td", {}, numberInput(["legs", i, key])));
    S.fields.set(pathText(["legs", i]), row.lastChild);
    table.append(row);
  });
  sec.append(table);
  return sec;
}

function jointEntries() {
  const out = [];
  const j = S.problem.joints || {};
  for (const side of ["base", "platform"]) if (j[side]) out.push({ path: ["joints", side], label: `${side} joints (every leg)` });
  S.problem.legs.forEach((leg, i) => {
    for (const side of ["base_joint", "platform_joint"]) {
      if (leg[side]) out.push({ path: ["legs", i, side], label: `leg ${i + 1} ${side.replace("_", " ")}` });
    }
  });
  return out;
}

function rotateY(n, deg) {  // turn a vector about the frame's y axis (the pyramid tilt)
  const t = (deg * Math.PI) / 180, c = Math.cos(t), s = Math.sin(t);
  const [x, y, z] = n.map(Number);
  return [c * x + s * z, y, -s * x + c * z].map((v) => Number(v.toPrecision(6)));
}

function jointsSection() {
  const sec = section("Joint limits");
  sec.append(el("div", { class: "hint", text: "cones: half-angle in degrees about the axis; pyramids: outward face normals, tilted together about the frame's y axis" }));
  const entries = jointEntries();
  if (!entries.length) sec.append(el("div", { class: "muted", text: "no joint limits in this problem" }));
  for (const { path, label } of entries) {
    const limit = getAt(path);
    const card = el("div", { class: "card", "data-path": pathText(path) });
    S.fields.set(pathText(path), card);
    card.append(el("div", { class: "card-head" }, el("span", { text: `${label}, frame ${limit.frame || "radial"}` }),
      el("button", { class: "small", text: "remove", title: "remove this limit", onclick: () => {
        const parent = getAt(path.slice(0, -1));
        if (path[0] === "joints") { delete parent[path[1]]; if (!Object.keys(parent).length) delete S.problem.joints; }
        else parent[path[path.length - 1]] = null;
        buildControls(); edited();
      } })));
    if (limit.cone) {
      const cp = [...path, "cone", "half_angle"];
      const input = numberInput(cp, { onchange: () => { slider.value = String(getAt(cp)); } });
      const slider = el("input", { type: "range", min: "1", max: "90", step: "0.5", value: String(limit.cone.half_angle), "aria-label": `${pathText(cp)} slider` });
      slider.addEventListener("input", () => { setAt(cp, Number(slider.value)); input.value = slider.value; edited(); });
      card.append(el("div", { class: "row slider-row" }, el("span", { class: "label", text: "cone half-angle" }), slider, input));
      card.append(el("div", { class: "row" }, el("span", { class: "label", text: "cone axis" }), vector([...path, "cone", "axis"])));
    }
    if (limit.pyramid) {
      const key = pathText(path);
      if (!S.pyramids[key]) S.pyramids[key] = clone(limit.pyramid);
      const tilt = S.tilts[key] || 0;
      const shown = el("span", { class: "muted", text: `${fmt(tilt)}°` });
      const slider = el("input", { type: "range", min: "-45", max: "45", step: "0.5", value: String(tilt), "aria-label": `${key} pyramid tilt` });
      slider.addEventListener("input", () => {
        const t = Number(slider.value);
        S.tilts[key] = t;
        shown.textContent = `${fmt(t)}°`;
        limit.pyramid = S.pyramids[key].map((n) => rotateY(n, t));
        limit.pyramid.forEach((n, f) => n.forEach((v, c) => {
          const input = S.fields.get(pathText([...path, "pyramid", f, c]));
          if (input) input.value = String(v);
        }));
        edited();
      });
      card.append(el("div", { class: "row slider-row" }, el("span", { class: "label", text: "pyramid tilt" }), slider, shown));
      const faces = el("div", { "data-path": pathText([...path, "pyramid"]) });
      S.fields.set(pathText([...path, "pyramid"]), faces);
      limit.pyramid.forEach((_, f) => faces.append(el("div", { class: "item" }, el("span", { class: "index", text: `n${f + 1}` }),
        vector([...path, "pyramid", f], () => { S.pyramids[key] = clone(limit.pyramid); S.tilts[key] = 0; }))));
      card.append(faces);
    }
    sec.append(card);
  }
  const j = S.problem.joints || {};
  for (const side of ["base", "platform"]) {
    if (j[side]) continue;
    sec.append(el("button", { class: "small", text: `add a ${side} cone (every leg)`, onclick: () => {
      S.problem.joints = S.problem.joints || {};
      S.problem.joints[side] = { frame: "radial", cone: { axis: [0, 0, 1], half_angle: 45 } };
      S.kinds.joints = true;
      buildControls(); edited();
    } }));
  }
  return sec;
}

function vector(path, onchange = null) {
  const box = el("span", { class: "vec", "data-path": pathText(path) });
  S.fields.set(pathText(path), box);
  const value = getAt(path);
  value.forEach((_, k) => box.append(numberInput([...path, k], { onchange })));
  return box;
}

function motionsSection() {
  const sec = section("Trajectories");
  sec.append(el("div", { class: "hint", text: `platform-centre paths (${lengthUnit({ computed: false })}) at a constant orientation [psi, theta, phi] (degrees); consecutive points are segments` }));
  sec.append(generic(S.problem.trajectories, ["trajectories"]));
  return sec;
}

// A generic editor: numbers as fields, lists with add and remove. It shows any
// problem key it does not know (e.g. workspaces), as the server's errors name them.
function generic(value, path) {
  const key = pathText(path);
  if (Array.isArray(value)) {
    const flat = value.length > 0 && value.length <= 6 && value.every((v) => typeof v === "number" || typeof v === "string");
    if (flat) return vector(path);
    const list = el("div", { class: "list", "data-path": key });
    S.fields.set(key, list);
    value.forEach((item, i) => {
      const isObject = item && typeof item === "object" && !Array.isArray(item);
      // The last item stays (a problem needs a trajectory, a path a point): no dead end.
      const remove = value.length > 1
        ? el("button", { class: "small", text: "×", title: "remove", onclick: () => { value.splice(i, 1); buildControls(); edited(); } })
        : null;
      if (isObject) {
        const card = el("div", { class: "card", "data-path": pathText([...path, i]) });
        card.append(el("div", { class: "card-head" }, el("span", { text: `${path[path.length - 1]} ${i}${item.name ? ": " + item.name : ""}` }), remove));
        card.append(generic(item, [...path, i]));
        S.fields.set(pathText([...path, i]), card);
        list.append(card);
      } else {
        const row = el("div", { class: "item", "data-path": pathText([...path, i]) }, el("span", { class: "index", text: String(i) }), generic(item, [...path, i]), remove);
        S.fields.set(pathText([...path, i]), row);
        list.append(row);
      }
    });
    if (value.length) {
      list.append(el("button", { class: "small", text: `add (copy of the last)`, onclick: () => {
        value.push(clone(value[value.length - 1])); buildControls(); edited();
      } }));
    }
    return list;
  }
  if (value && typeof value === "object") {
    const box = el("div", { class: "object", "data-path": key });
    S.fields.set(key, box);
    for (const k of Object.keys(value)) {
      const v = value[k];
      const sub = [...path, k];
      let field;
      if (typeof v === "number" || S.numeric.has(pathText(sub))) field = numberInput(sub);
      else if (typeof v === "string") field = textInput(sub);
      else if (typeof v === "boolean") {
        field = el("input", { type: "checkbox", "data-path": pathText(sub) });
        field.checked = v;
        field.addEventListener("change", () => { setAt(sub, field.checked); edited(); });
        S.fields.set(pathText(sub), field);
      } else if (v === null) field = el("span", { class: "muted", text: "null" });
      else field = generic(v, sub);
      box.append(el("div", { class: "item" }, el("span", { class: "generic-key", text: k }), field));
    }
    return box;
  }
  if (typeof value === "string" && !S.numeric.has(key)) return textInput(path);
  return numberInput(path);
}

function computationSection() {
  const sec = section("Computation");
  const tol = el("select", { id: "tolerance", "aria-label": "boundary tolerance" });
  for (const t of [1e-3, 1e-4, 1e-5, 1e-6]) {
    const o = el("option", { value: String(t), text: t.toExponential(0) });
    if (t === S.tolerance) o.selected = true;
    tol.append(o);
  }
  tol.addEventListener("change", () => { S.tolerance = Number(tol.value); edited(); });
  sec.append(el("div", { class: "row" }, el("span", { class: "label", text: "tolerance" }), tol));
  sec.append(el("div", { class: "hint", text: "the regions' boundary error, relative to the window's larger side" }));
  sec.append(el("div", { class: "subhead", text: "constraint kinds" }));
  const present = { length: true, joints: !!(S.problem.joints || S.problem.legs.some((l) => l.base_joint || l.platform_joint)), interference: !!S.problem.interference };
  for (const kind of S.initial.kinds) {
    const switchable = S.initial.switchable.includes(kind);
    const box = el("input", { type: "checkbox", id: `kind-${kind}`, "aria-label": `constraint kind ${kind}` });
    box.checked = present[kind] && (S.kinds[kind] !== false);
    box.disabled = !switchable || !present[kind];
    box.addEventListener("change", () => { S.kinds[kind] = box.checked; edited(); });
    const note = !present[kind] ? " (not in this problem)" : (!switchable ? " (always)" : "");
    sec.append(el("label", { class: "row" }, box, `${kind}${note}`));
  }
  if (S.problem.interference) {
    sec.append(el("div", { class: "row" }, el("span", { class: "label", text: "link diameter" }), numberInput(["interference", "link_diameter"])));
  } else {
    sec.append(el("button", { class: "small", text: "add link interference", onclick: () => {
      S.problem.interference = { link_diameter: 0 }; S.kinds.interference = true; buildControls(); edited();
    } }));
  }
  sec.append(el("div", { class: "hint", text: "kinds turned off are left out of the region, the check and the exports" }));
  if (S.problem.window) {
    sec.append(el("div", { class: "subhead", text: "window" }));
    sec.append(generic(S.problem.window, ["window"]));
  }
  return sec;
}

// ------------------------------------------------------------------ the plane

const plane = {
  svg: null, w: 0, h: 0, margin: { l: 62, r: 14, t: 12, b: 46 },
  toScreen(x, y) { const v = S.view; return [v.tx + v.k * x, v.ty - v.k * y]; },
  toWorld(px, py) { const v = S.view; return [(px - v.tx) / v.k, (v.ty - py) / v.k]; },
};

function measurePlane() {
  const r = plane.svg.getBoundingClientRect();
  plane.w = Math.max(200, r.width);
  plane.h = Math.max(200, r.height);
  plane.svg.setAttribute("viewBox", `0 0 ${plane.w} ${plane.h}`);
  const m = plane.margin;
  const clip = document.getElementById("clip-rect");
  clip.setAttribute("x", m.l); clip.setAttribute("y", m.t);
  clip.setAttribute("width", plane.w - m.l - m.r); clip.setAttribute("height", plane.h - m.t - m.b);
}

function fitView() {
  if (!S.region) return;
  const w = S.region.window, m = plane.margin;
  const pw = plane.w - m.l - m.r, ph = plane.h - m.t - m.b;
  const dx = w.R1[1] - w.R1[0], dy = w.r1[1] - w.r1[0];
  const k = 0.96 * Math.min(pw / dx, ph / dy);
  const cx = (w.R1[0] + w.R1[1]) / 2, cy = (w.r1[0] + w.r1[1]) / 2;
  S.view = { k, tx: m.l + pw / 2 - k * cx, ty: m.t + ph / 2 + k * cy };
}

function visibleShare(w) {  // the fraction of the window's area inside the view
  const m = plane.margin;
  const [x0, y1] = plane.toWorld(m.l, m.t), [x1, y0] = plane.toWorld(plane.w - m.r, plane.h - m.b);
  const dx = Math.min(x1, w.R1[1]) - Math.max(x0, w.R1[0]), dy = Math.min(y1, w.r1[1]) - Math.max(y0, w.r1[0]);
  const area = (w.R1[1] - w.R1[0]) * (w.r1[1] - w.r1[0]);
  return dx > 0 && dy > 0 && area > 0 ? (dx * dy) / area : 0;
}

function ringsPath(geometry) {
  if (!geometry || !geometry.coordinates) return "";
  const polys = geometry.type === "Polygon" ? [geometry.coordinates] : geometry.type === "MultiPolygon" ? geometry.coordinates : [];
  let d = "";
  for (const poly of polys) for (const ring of poly) {
    ring.forEach(([x, y], i) => { d += `${i ? "L" : "M"}${x} ${y}`; });
    d += "Z";
  }
  return d;
}

function niceStep(range, target) {
  const raw = range / target, mag = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const f of [1, 2, 2.5, 5, 10]) if (f * mag >= raw) return f * mag;
  return 10 * mag;
}

function drawAxes() {
  const grid = document.getElementById("grid"), axes = document.getElementById("axes");
  grid.replaceChildren(); axes.replaceChildren();
  grid.setAttribute("class", "grid"); axes.setAttribute("class", "axis");
  const m = plane.margin, x0 = m.l, x1 = plane.w - m.r, y0 = m.t, y1 = plane.h - m.b;
  const [wx0, wy1] = plane.toWorld(x0, y0), [wx1, wy0] = plane.toWorld(x1, y1);
  const sx = niceStep(wx1 - wx0, Math.max(3, (x1 - x0) / 90)), sy = niceStep(wy1 - wy0, Math.max(3, (y1 - y0) / 60));
  const decimals = (s) => {  // as many as the step needs: 2.5 -> 1, 0.25 -> 2, 5 -> 0
    let d = 0;
    while (d < 10 && Math.abs(Math.round(s * 10 ** d) - s * 10 ** d) > 1e-6) d += 1;
    return d;
  };
  for (let x = Math.ceil(wx0 / sx) * sx; x <= wx1 + 1e-9 * sx; x += sx) {
    const [px] = plane.toScreen(x, 0);
    grid.append(svg("line", { x1: px, x2: px, y1: y0, y2: y1 }));
    axes.append(svg("line", { x1: px, x2: px, y1: y1, y2: y1 + 5 }));
    const t = svg("text", { x: px, y: y1 + 18, "text-anchor": "middle" }); t.textContent = x.toFixed(decimals(sx)); axes.append(t);
  }
  for (let y = Math.ceil(wy0 / sy) * sy; y <= wy1 + 1e-9 * sy; y += sy) {
    const [, py] = plane.toScreen(0, y);
    grid.append(svg("line", { x1: x0, x2: x1, y1: py, y2: py }));
    axes.append(svg("line", { x1: x0 - 5, x2: x0, y1: py, y2: py }));
    const t = svg("text", { x: x0 - 8, y: py + 4, "text-anchor": "end" }); t.textContent = y.toFixed(decimals(sy)); axes.append(t);
  }
  axes.append(svg("path", { d: `M${x0} ${y0}V${y1}H${x1}`, fill: "none" }));
  const tx = svg("text", { x: (x0 + x1) / 2, y: plane.h - 8, "text-anchor": "middle", class: "title" });
  tx.textContent = `R1, base radius (${lengthUnit()})`;
  const ty = svg("text", { x: 14, y: (y0 + y1) / 2, "text-anchor": "middle", class: "title", transform: `rotate(-90 14 ${(y0 + y1) / 2})` });
  ty.textContent = `r1, platform radius (${lengthUnit()})`;
  axes.append(tx, ty);
}

function applyView() {
  const v = S.view;
  document.getElementById("world").setAttribute("transform", `matrix(${v.k} 0 0 ${-v.k} ${v.tx} ${v.ty})`);
  drawAxes();
  drawOverlay();
}

function drawRegion() {
  const r = S.region;
  const w = r.window;
  // Fit the window at first; later only when most of the new window is out of sight
  // (a stroke moved by a slider changes the window a little: the view stays put).
  if (!S.view || (!S.userView && visibleShare(w) < 0.6)) fitView();
  document.getElementById("window-rect").setAttribute("d", `M${w.R1[0]} ${w.r1[0]}H${w.R1[1]}V${w.r1[1]}H${w.R1[0]}Z`);
  document.getElementById("common").setAttribute("d", ringsPath(r.common));
  document.getElementById("inner").setAttribute("d", ringsPath(r.inner));
  const legs = document.getElementById("legs");
  legs.replaceChildren();
  r.legs.forEach((g, i) => legs.append(svg("path", { d: ringsPath(g), class: "leg-outline", stroke: LEG_COLOURS[i % 10], "data-leg": i + 1 })));
  const area = document.getElementById("area");
  area.dataset.area = String(r.area);
  area.textContent = `whole robot: area ${fmt(r.area, 6)}`;
  const off = r.kinds_off.length ? ` · off: ${r.kinds_off.join(", ")}` : "";
  document.getElementById("region-info").textContent = r.bounds
    ? `(inner bound ${fmt(r.inner_area, 6)}) · R1 ∈ [${fmt(r.bounds[0])}, ${fmt(r.bounds[2])}], r1 ∈ [${fmt(r.bounds[1])}, ${fmt(r.bounds[3])}] · boundary error ≤ ${fmt(r.error_bound, 2)}${off}`
    : `boundary error ≤ ${fmt(r.error_bound, 2)}${off}`;
  document.getElementById("timing").textContent = `server ${r.compute_ms.toFixed(0)} ms`;
  const note = document.getElementById("empty-note");
  note.hidden = !!r.bounds;
  note.textContent = r.bounds ? "" : `No design: the whole robot's region is empty, because ${r.empty_reason}`;
  drawLegend();
  applyView();
}

function drawDetails() {
  const d = S.details;
  const best = document.getElementById("design-best");
  const button = document.getElementById("inspect-best");
  if (d.design) {
    best.innerHTML = "";
    const u = lengthUnit(), t = d.design.turned;
    const turned = t.base || t.platform
      ? ` (built with the ${[t.base ? "base" : "", t.platform ? "platform" : ""].filter(Boolean).join(" and ")} attachments turned by 180°)` : "";
    best.append(`design to build R1 = ${fmt(d.design.R1, 5)} ${u}, r1 = ${fmt(d.design.r1, 5)} ${u}${turned}, tolerance ${fmt(d.design.tolerance, 3)} ${u}, condition ${fmt(d.design.condition, 3)} `,
      el("span", { class: d.design.verified ? "muted" : "neg", text: d.design.verified ? "(verified by check)" : "(FAILED its check: a bug)" }));
    button.disabled = false;
  } else {
    best.textContent = `no buildable design: ${d.design_empty_reason}`;
    button.disabled = true;
  }
  const shares = document.getElementById("shares");
  shares.replaceChildren();
  if (d.attribution.shares.length) {
    shares.append("boundary bound by: ");
    d.attribution.shares.slice(0, 6).forEach((s, i) => {
      const what = s.leg ? `leg ${s.leg} ${s.kind}${s.constraint ? " " + s.constraint : ""}` : "the window's edge";
      shares.append(el("b", { text: `${what} ${(100 * s.share).toFixed(0)}%` }), i < Math.min(5, d.attribution.shares.length - 1) ? " · " : "");
    });
  }
  drawOverlay();
}

function marker(shape, x, y, size, attrs) {
  if (shape === "square") return svg("rect", Object.assign({ x: x - size, y: y - size, width: 2 * size, height: 2 * size }, attrs));
  if (shape === "diamond") return svg("path", Object.assign({ d: `M${x} ${y - size * 1.3}L${x + size * 1.3} ${y}L${x} ${y + size * 1.3}L${x - size * 1.3} ${y}Z` }, attrs));
  if (shape === "dot") return svg("circle", Object.assign({ cx: x, cy: y, r: size * 0.6 }, attrs));
  return svg("circle", Object.assign({ cx: x, cy: y, r: size }, attrs));
}

function drawOverlay() {
  const g = document.getElementById("overlay");
  g.replaceChildren();
  const circle = document.getElementById("tol-circle");
  if (!S.view) return;
  const d = S.details;
  if (d && d.attribution) {
    for (const [x, y, leg, kind, constraint] of d.attribution.points) {
      const [px, py] = plane.toScreen(x, y);
      const m = marker(KIND_SHAPES[kind] || "circle", px, py, 2.6, {
        fill: leg ? LEG_COLOURS[(leg - 1) % 10] : "#9aa3ad", stroke: "#fff", "stroke-width": 0.6, class: "attribution",
      });
      const title = svg("title"); title.textContent = leg ? `leg ${leg}, ${kind}${constraint ? ": " + constraint : ""}` : "window edge";
      m.append(title); g.append(m);
    }
  }
  if (d && d.design) {
    const [x, y] = d.design.plane;  // where the design lies in the regions' plane
    circle.setAttribute("cx", x); circle.setAttribute("cy", y); circle.setAttribute("r", d.design.tolerance);
    const [px, py] = plane.toScreen(x, y);
    g.append(svg("path", { d: `M${px - 6} ${py}H${px + 6}M${px} ${py - 6}V${py + 6}`, stroke: "#c0580a", "stroke-width": 2, id: "best-marker" }));
  } else circle.setAttribute("r", 0);
  if (S.selected) {
    const [px, py] = plane.toScreen(S.selected[0], S.selected[1]);
    const c = S.check;
    const same = c && c.R1 === S.selected[0] && c.r1 === S.selected[1];
    const colour = same ? (c.valid ? "#1f7a3a" : "#b3261e") : "#555";
    g.append(svg("circle", { cx: px, cy: py, r: 5.5, fill: "none", stroke: colour, "stroke-width": 2.2, id: "selected-marker" }));
    g.append(svg("circle", { cx: px, cy: py, r: 1.6, fill: colour }));
  }
}

function drawLegend() {
  const box = document.getElementById("legend");
  box.replaceChildren();
  const sw = (attrs, tag = "rect") => { const s = svg("svg", { width: 16, height: 10 }); const e = svg(tag, attrs); s.append(e); return s; };
  box.append(el("div", {}, sw({ x: 1, y: 1, width: 14, height: 8, fill: "#3b6fb6", "fill-opacity": 0.3, stroke: "#1f4a87" }), "whole robot"));
  box.append(el("div", {}, sw({ d: "M1 5H15", stroke: "#0b2447", "stroke-dasharray": "4 2", fill: "none" }, "path"), "inner bound (guaranteed)"));
  const legs = el("div", {}, "legs ");
  S.region.legs.forEach((_, i) => legs.append(el("span", { class: "swatch", style: `background:${LEG_COLOURS[i % 10]}`, title: `leg ${i + 1}` })));
  box.append(legs);
  box.append(el("div", {}, sw({ d: "M8 1V9M4 5H12", stroke: "#c0580a", "stroke-width": 2, fill: "none" }, "path"), "design to build (buildable, deepest), tolerance circle"));
  box.append(el("div", { class: "muted", text: "boundary marks: ● length ■ joints ◆ interference, in the leg's colour" }));
}

function setupPlane() {
  plane.svg = document.getElementById("plane");
  let drag = null;
  plane.svg.addEventListener("pointerdown", (e) => {
    drag = { x: e.clientX, y: e.clientY, tx: S.view ? S.view.tx : 0, ty: S.view ? S.view.ty : 0, moved: false };
    plane.svg.setPointerCapture(e.pointerId);
  });
  plane.svg.addEventListener("pointermove", (e) => {
    const r = plane.svg.getBoundingClientRect();
    if (S.view) {
      const [x, y] = plane.toWorld(e.clientX - r.left, e.clientY - r.top);
      document.getElementById("cursor").textContent = `R1 = ${fmt(x, 5)}, r1 = ${fmt(y, 5)}`;
    }
    if (!drag || !S.view) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    if (Math.abs(dx) + Math.abs(dy) > 3) { drag.moved = true; plane.svg.classList.add("panning"); }
    if (drag.moved) { S.view.tx = drag.tx + dx; S.view.ty = drag.ty + dy; S.userView = true; applyView(); }
  });
  plane.svg.addEventListener("pointerup", (e) => {
    plane.svg.classList.remove("panning");
    if (drag && !drag.moved && S.view) {
      const r = plane.svg.getBoundingClientRect();
      const [x, y] = plane.toWorld(e.clientX - r.left, e.clientY - r.top);
      requestCheck(Number(x.toPrecision(8)), Number(y.toPrecision(8)));
    }
    drag = null;
  });
  plane.svg.addEventListener("wheel", (e) => {
    e.preventDefault();
    const r = plane.svg.getBoundingClientRect();
    zoom(Math.exp(-e.deltaY * 0.0015), e.clientX - r.left, e.clientY - r.top);
  }, { passive: false });
  document.getElementById("zoom-in").onclick = () => zoom(1.4);
  document.getElementById("zoom-out").onclick = () => zoom(1 / 1.4);
  document.getElementById("zoom-fit").onclick = () => { S.userView = false; fitView(); applyView(); };
  window.addEventListener("resize", () => { measurePlane(); if (S.region) { if (!S.userView) fitView(); applyView(); } });
}

function zoom(f, px, py) {
  if (!S.view) return;
  if (px === undefined) { px = plane.w / 2; py = plane.h / 2; }
  const [x, y] = plane.toWorld(px, py);
  S.view.k *= f;
  S.view.tx = px - S.view.k * x;
  S.view.ty = py + S.view.k * y;
  S.userView = true;
  applyView();
}

// ------------------------------------------------------------------ the verdict

function drawVerdict(keepPose) {
  const c = S.check;
  document.getElementById("verdict-card").hidden = false;
  const badge = document.getElementById("verdict");
  badge.textContent = c.valid ? "VALID" : "INVALID";
  badge.className = `badge ${c.valid ? "valid" : "invalid"}`;
  badge.dataset.valid = String(c.valid);
  document.getElementById("verdict-design").textContent = `R1 = ${fmt(c.R1, 6)}, r1 = ${fmt(c.r1, 6)}`;
  document.getElementById("verdict-margin").textContent = `worst margin ${fmt(c.margin)} · kinds checked: ${c.kinds.join(", ") || "none"} (${c.compute_ms.toFixed(0)} ms)`;
  const w = c.worst;
  document.getElementById("verdict-worst").textContent = w
    ? `${w.constraint} of leg${w.legs.length > 1 ? "s" : ""} ${w.legs.join(" and ")} (${w.kind}), trajectory ${w.trajectory_name ? "'" + w.trajectory_name + "'" : w.trajectory} segment ${w.segment} at λ = ${fmt(w.lambda)}, point (${w.point.map((v) => fmt(v)).join(", ")}); margin ${fmt(w.margin)}`
    : "none (no constraint to check)";
  const reasons = document.getElementById("verdict-reasons");
  reasons.replaceChildren(...c.reasons.map((r) => el("li", { text: r })));
  if (c.more_reasons) reasons.append(el("li", { text: `and ${c.more_reasons} more` }));
  const table = document.getElementById("leg-margins");
  table.replaceChildren();
  const head = el("tr", {}, el("th", { text: "leg" }));
  const unit = (k) => (KIND_UNITS[k] === "length" ? lengthUnit() : KIND_UNITS[k]);
  for (const k of c.kinds) head.append(el("th", { text: `${k}${unit(k) ? " (" + unit(k) + ")" : ""}` }));
  table.append(head);
  c.legs.forEach((row, i) => {
    const tr = el("tr", {}, el("td", {}, el("span", { class: "swatch", style: `background:${LEG_COLOURS[i % 10]}` }), String(i + 1)));
    for (const k of c.kinds) { const m = row[k]; tr.append(el("td", { class: m === null ? "" : m < 0 ? "neg" : "pos", text: fmt(m) })); }
    table.append(tr);
  });
  const select = document.getElementById("pose-trajectory");
  const previous = select.value;
  select.replaceChildren(...c.robot.trajectories.map((t, i) => el("option", { value: String(i), text: `trajectory ${i}${t.name ? ": " + t.name : ""}` })));
  if (keepPose && previous !== "" && Number(previous) < c.robot.trajectories.length) select.value = previous;
  else if (w) goWorst(); else { S.pose.trajectory = 0; S.pose.s = 0; }
  if (keepPose) select.value = String(S.pose.trajectory);
  robotFit();
  drawRobot();
  drawOverlay();
}

function goWorst() {
  const w = S.check && S.check.worst;
  if (!w) return;
  const t = S.check.robot.trajectories[w.trajectory];
  const nseg = Math.max(1, t.path.length - 1);
  S.pose.trajectory = w.trajectory;
  S.pose.s = (w.segment + w.lambda) / nseg;
  document.getElementById("pose-trajectory").value = String(w.trajectory);
  document.getElementById("pose-slider").value = String(Math.round(S.pose.s * 1000));
}

// ------------------------------------------------------------------ the robot in 3-D

const robot = { scale: 1, cx: 0, cy: 0 };

function centreAt(t, s) {  // the platform centre at s in [0, 1] along the polyline (by segment)
  const n = t.path.length;
  if (n === 1) return t.path[0];
  const u = Math.min(Math.max(s, 0), 1) * (n - 1), k = Math.min(Math.floor(u), n - 2), lam = u - k;
  return [0, 1, 2].map((c) => t.path[k][c] + lam * (t.path[k + 1][c] - t.path[k][c]));
}

function project([x, y, z]) {
  const { az, el: e } = S.pose;
  const u = -Math.sin(az) * x + Math.cos(az) * y;
  const d = Math.cos(az) * x + Math.sin(az) * y;
  const v = z * Math.cos(e) - d * Math.sin(e);
  return [u, v, d * Math.cos(e) + z * Math.sin(e)];
}

function robotFit() {
  const c = S.check; if (!c) return;
  const pts = [...c.robot.base];
  for (const t of c.robot.trajectories) for (const p of t.path) for (const b of t.platform) pts.push([p[0] + b[0], p[1] + b[1], p[2] + b[2]]);
  pts.push([0, 0, 0]);
  // a turn of the view must not change the scale: fit the bounding sphere
  const mid = [0, 1, 2].map((k) => (Math.min(...pts.map((p) => p[k])) + Math.max(...pts.map((p) => p[k]))) / 2);
  const rad = Math.max(1e-9, ...pts.map((p) => Math.hypot(p[0] - mid[0], p[1] - mid[1], p[2] - mid[2])));
  robot.mid = mid;
  robot.scale = 0.5 * Math.min(340, 280) / rad;
}

function drawRobot() {
  const c = S.check; if (!c) return;
  const canvas = document.getElementById("robot");
  const dpr = window.devicePixelRatio || 1;
  if (canvas.width !== 340 * dpr) { canvas.width = 340 * dpr; canvas.height = 280 * dpr; }
  const g = canvas.getContext("2d");
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  g.clearRect(0, 0, 340, 280);
  const [mu, mv] = project(robot.mid);
  const P = (p) => { const [u, v] = project(p); return [170 + robot.scale * (u - mu), 140 - robot.scale * (v - mv)]; };
  const t = c.robot.trajectories[S.pose.trajectory];
  const C = centreAt(t, S.pose.s);
  const A = c.robot.base, B = t.platform.map((b) => [C[0] + b[0], C[1] + b[1], C[2] + b[2]]);
  const order = A.map((a, i) => [Math.atan2(a[1], a[0]), i]).sort((p, q) => p[0] - q[0]).map((p) => p[1]);
  const orderB = t.platform.map((b, i) => [Math.atan2(b[1], b[0]), i]);
  // ground circle and axes
  g.lineWidth = 1; g.strokeStyle = "#e3e7ec";
  const R = Math.max(...A.map((a) => Math.hypot(a[0], a[1]))) * 1.25 || 1;
  g.beginPath();
  for (let k = 0; k <= 48; k++) { const a = (2 * Math.PI * k) / 48; const [x, y] = P([R * Math.cos(a), R * Math.sin(a), 0]); k ? g.lineTo(x, y) : g.moveTo(x, y); }
  g.stroke();
  const axis = (v, colour, name) => { const [x0, y0] = P([0, 0, 0]); const [x1, y1] = P(v); g.strokeStyle = colour; g.beginPath(); g.moveTo(x0, y0); g.lineTo(x1, y1); g.stroke(); g.fillStyle = colour; g.fillText(name, x1 + 2, y1 - 2); };
  g.font = "11px sans-serif";
  axis([R * 0.5, 0, 0], "#c44", "x"); axis([0, R * 0.5, 0], "#4a4", "y"); axis([0, 0, R * 0.5], "#44c", "z");
  // trajectory path
  g.setLineDash([4, 3]); g.strokeStyle = "#8a94a0"; g.beginPath();
  t.path.forEach((p, k) => { const [x, y] = P(p); k ? g.lineTo(x, y) : g.moveTo(x, y); }); g.stroke(); g.setLineDash([]);
  const poly = (pts, idx, fill, stroke) => { g.beginPath(); idx.forEach((i, k) => { const [x, y] = P(pts[i]); k ? g.lineTo(x, y) : g.moveTo(x, y); }); g.closePath(); g.fillStyle = fill; g.fill(); g.strokeStyle = stroke; g.lineWidth = 1.2; g.stroke(); };
  poly(A, order, "rgba(120,130,145,0.25)", "#6b7683");
  // legs, far ones first
  const lengths = A.map((a, i) => Math.hypot(B[i][0] - a[0], B[i][1] - a[1], B[i][2] - a[2]));
  const legs = A.map((a, i) => i).sort((i, j) => project(A[i])[2] + project(B[i])[2] - project(A[j])[2] - project(B[j])[2]);
  for (const i of legs) {
    const bad = lengths[i] < c.robot.rho_min[i] - 1e-9 || lengths[i] > c.robot.rho_max[i] + 1e-9;
    const [x0, y0] = P(A[i]), [x1, y1] = P(B[i]);
    g.strokeStyle = LEG_COLOURS[i % 10]; g.lineWidth = bad ? 4 : 2.4;
    g.setLineDash(bad ? [6, 3] : []);
    g.beginPath(); g.moveTo(x0, y0); g.lineTo(x1, y1); g.stroke(); g.setLineDash([]);
    g.fillStyle = "#333"; g.beginPath(); g.arc(x0, y0, 2.2, 0, 7); g.fill(); g.beginPath(); g.arc(x1, y1, 2.2, 0, 7); g.fill();
  }
  poly(B, orderB.sort((p, q) => p[0] - q[0]).map((p) => p[1]), "rgba(59,111,182,0.30)", "#1f4a87");
  const [cx, cy] = P(C); g.fillStyle = "#c0580a"; g.beginPath(); g.arc(cx, cy, 2.5, 0, 7); g.fill();
  // the pose's numbers
  const nseg = Math.max(1, t.path.length - 1), u = S.pose.s * nseg, k = Math.min(Math.floor(u), nseg - 1);
  document.getElementById("pose-info").textContent = `segment ${k}, λ = ${fmt(u - k, 3)}: centre (${C.map((v) => fmt(v)).join(", ")}), orientation [${t.orientation.map((v) => fmt(v)).join(", ")}]°`;
  const table = document.getElementById("pose-legs");
  table.replaceChildren(el("tr", {}, el("th", { text: "leg" }), el("th", { text: "length" }), el("th", { text: "rho_min" }), el("th", { text: "rho_max" })));
  lengths.forEach((L, i) => {
    const bad = L < c.robot.rho_min[i] - 1e-9 || L > c.robot.rho_max[i] + 1e-9;
    table.append(el("tr", {}, el("td", {}, el("span", { class: "swatch", style: `background:${LEG_COLOURS[i % 10]}` }), String(i + 1)),
      el("td", { class: bad ? "neg" : "", text: fmt(L, 5) }), el("td", { text: fmt(c.robot.rho_min[i]) }), el("td", { text: fmt(c.robot.rho_max[i]) })));
  });
}

function setupRobot() {
  const canvas = document.getElementById("robot");
  let drag = null;
  canvas.addEventListener("pointerdown", (e) => { drag = { x: e.clientX, y: e.clientY, az: S.pose.az, el: S.pose.el }; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    S.pose.az = drag.az - (e.clientX - drag.x) * 0.01;
    S.pose.el = Math.max(-1.5, Math.min(1.5, drag.el + (e.clientY - drag.y) * 0.01));
    drawRobot();
  });
  canvas.addEventListener("pointerup", () => { drag = null; });
  const slider = document.getElementById("pose-slider");
  slider.addEventListener("input", () => { S.pose.s = Number(slider.value) / 1000; drawRobot(); });
  document.getElementById("pose-trajectory").addEventListener("change", (e) => { S.pose.trajectory = Number(e.target.value); drawRobot(); });
  document.getElementById("pose-worst").onclick = () => { goWorst(); drawRobot(); };
  const play = document.getElementById("pose-play");
  play.onclick = () => {
    S.pose.playing = !S.pose.playing;
    play.innerHTML = S.pose.playing ? "&#10074;&#10074;" : "&#9654;";
    let last = performance.now();
    const step = (now) => {
      if (!S.pose.playing) return;
      S.pose.s += (now - last) / 3000; last = now;
      if (S.pose.s > 1) S.pose.s = 0;
      slider.value = String(Math.round(S.pose.s * 1000));
      drawRobot();
      requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
  };
  document.getElementById("inspect-best").onclick = () => {
    const d = S.details && S.details.design;
    if (d) requestCheck(d.plane[0], d.plane[1]);
  };
}

// ------------------------------------------------------------------ exports and start

function download(name, text, type) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = el("a", { href: url, download: name });
  document.body.append(a); a.click(); a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

function setupExports() {
  const status = document.getElementById("export-status");
  const run = async (what, url, name, type) => {
    status.textContent = `${what}…`;
    const res = await post(`export-${what}`, url, requestBody());
    if (!res) return;
    if (res.status !== 200) { status.textContent = `${what}: not exported`; showError(res.data.error); return; }
    download(name, res.data, type);
    status.textContent = `${what}: also written to ${res.headers.get("X-Written-To")} in the output folder`;
  };
  document.getElementById("export-yaml").onclick = () => run("YAML", "/api/export/yaml", "problem.yaml", "application/yaml");
  document.getElementById("export-geojson").onclick = () => run("GeoJSON", "/api/export/geojson", "regions.geojson", "application/geo+json");
  document.getElementById("export-report").onclick = () => run("report", "/api/export/report", "report.html", "text/html");
}

function loadProblem(problem) {
  S.problem = problem;
  S.pyramids = {}; S.tilts = {}; S.kinds = {}; S.numeric = new Set();
  for (const k of S.initial.switchable) S.kinds[k] = true;
  S.selected = null; S.check = null; S.details = null; S.userView = false; S.view = null;
  // An answer still on its way about the previous problem is not this one's.
  S.checkGen += 1;
  if (S.aborts.check) S.aborts.check.abort();
  clearTimeout(S.detailsTimer);
  document.getElementById("verdict-card").hidden = true;
  buildControls();
  edited();
}

async function start() {
  setupPlane(); setupRobot(); setupExports();
  measurePlane();
  const res = await fetch("/api/state");
  S.initial = await res.json();
  S.tolerance = S.initial.tolerance;
  const select = document.getElementById("example");
  select.append(el("option", { value: "", text: "(the starting problem)" }));
  for (const name of S.initial.examples) select.append(el("option", { value: name, text: name }));
  select.addEventListener("change", async () => {
    if (!select.value) { loadProblem(clone(S.initial.problem)); return; }
    const r = await fetch(`/api/example/${encodeURIComponent(select.value)}`);
    loadProblem((await r.json()).problem);
  });
  loadProblem(clone(S.initial.problem));
}

start();
