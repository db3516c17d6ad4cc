// BIRS operator GUI (vanilla JS, no external assets). Talks to the JSON API of the
// operator_gui node: /api/building, /api/map, /api/weights, /api/plan, /api/navigate,
// /api/cancel, /api/status (polled at 4 Hz), /api/export (the Findings panel); the Scan
// campaign panel's /api/campaign/* are campaign.js's; lifts, lift requests and "robot carried
// to this storey" (/api/lift/confirm, /api/storey) are storey.js's.
// One storey at a time: the storey selector picks the rooms, doors and passages shown. The
// robot and the BIM grid are on the stack's active storey only; other storeys show outlines.
// When the stack changes storey (the status's active_storey), the view follows it (storey.js).
// A fleet (the status lists robots): a robot selector ("nearest free robot" by default) for
// Plan, Move Robot and Cancel; every robot on the map in its state's colour, with its route.
"use strict";

const SVG_NS = "http://www.w3.org/2000/svg";
const POLL_MS = 250;
const RETRY_MS = 3000;

// Labels and grouping of the weights (the API gives the names; unknown names go in "Other").
const WEIGHT_GROUPS = [
  ["Wall material (w_m)", ["material_curtain_wall", "material_other"]],
  ["Room area (w_a)", ["area_small", "area_medium", "area_large", "area_small_below_m2", "area_large_above_m2"]],
  ["Scan age (w_s)", ["scan_recent", "scan_medium", "scan_old", "scan_recent_below_days", "scan_old_above_days"]],
  ["Hazard (w_h)", ["hazard_high", "hazard_low"]],
  ["Doors and passages (W_E)", ["door_push", "door_pull", "w_opening", "w_busy", "w_lift"]],
];
const WEIGHT_LABELS = {
  material_curtain_wall: ["curtain wall (glass)", ""], material_other: ["other walls", ""],
  area_small: ["small room", ""], area_medium: ["medium room", ""], area_large: ["large room", ""],
  area_small_below_m2: ["small below", "m²"], area_large_above_m2: ["large above", "m²"],
  scan_recent: ["recent scan", ""], scan_medium: ["medium age", ""], scan_old: ["old or never", ""],
  scan_recent_below_days: ["recent below", "days"], scan_old_above_days: ["old above", "days"],
  hazard_high: ["high hazard", ""], hazard_low: ["low hazard", ""],
  door_push: ["pushed door", ""], door_pull: ["pulled door", ""], w_opening: ["door-less passage", ""],
  w_busy: ["narrow, another robot's route", ""],
  w_lift: ["a lift ride between storeys", ""],
};
// A fleet robot's states (birs_planner.planning.fleet.STATES; "unknown": its follower never reported).
const ROBOT_STATES = ["idle", "driving", "waiting", "stopped", "unknown"];
const PASSAGE_KIND_LABELS = { opening: "opening", virtual: "virtual boundary", open_boundary: "open boundary" };
// A plain non-negative decimal: what the server accepts (it also rejects NaN and infinities).
const NUMBER_RE = /^\s*\+?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?\s*$/;

const state = {
  // rooms: those of the selected storey (sorted by label); roomsById: every storey's
  building: null, storey: null, rooms: [], roomsById: {}, weights: null, weightNames: [], route: null,
  bounds: null, mapMeta: null, status: null, navSeq: null, navStartRemaining: null,
  pendingHazardGoal: null, pendingHazardRobot: "", liveExtrasKey: "", fleetKey: "", loading: false,
  // the map's viewBox (SVG units = metres, y down): baseView shows the whole building
  view: null, baseView: null, tileImages: new Map(),
  // storeyPickedAt: when the supervisor last chose a storey (the view then stays on it a while)
  storeyPickedAt: 0, mapLoading: false,
};

const $ = (id) => document.getElementById(id);

class ApiError extends Error {
  constructor(status, message) { super(message); this.status = status; }
}

async function api(method, path, body) {
  const options = { method, cache: "no-store", headers: {} };
  if (body !== undefined) {
    options.headers["Content-Type"] = "application/json";
    options.body = JSON.stringify(body);
  }
  let resp;
  try {
    resp = await fetch(path, options);
  } catch (e) {
    throw new ApiError(0, "operator GUI server unreachable (is the operator_gui node running?)");
  }
  let data = null;
  try { data = await resp.json(); } catch (e) { data = null; }
  if (!resp.ok) throw new ApiError(resp.status, (data && data.error) || `HTTP ${resp.status} from ${path}`);
  return data;
}

function showMessage(text, kind = "error") {
  const el = $("message");
  el.textContent = text;
  el.className = kind;
  el.hidden = !text;
}

function fmt(x, digits = 2) {
  return Number(Number(x).toFixed(digits)).toString();
}

function roomLabel(room) { return room.long_name || room.name; }

function passageKindLabel(kind) { return PASSAGE_KIND_LABELS[kind] || kind; }

function storeyLabel(name) { return name || "(no storey)"; }

// A building without storeys still has one level to show: the active one ("").
function storeyNames() {
  const b = state.building;
  return b.storeys && b.storeys.length ? b.storeys : [b.active_storey || ""];
}

function onActiveStorey() { return Boolean(state.building) && state.storey === (state.building.active_storey || ""); }

// The grid's storey (the map server's /semantic_map says it; else the active one) is the one shown.
function mapOnShownStorey() {
  const m = state.mapMeta;
  return Boolean(m && state.building) && state.storey === (m.storey || state.building.active_storey || "");
}

// Equipment and map changes show on their room's storey; without a known room, on the robot's.
function onShownStorey(roomId) {
  const room = state.roomsById[roomId];
  return room ? room.storey === state.storey : onActiveStorey();
}

function optionText(room) {
  return room.long_name && room.long_name !== room.name ? `${room.long_name} (${room.name})` : room.name;
}

// One pending retry per loader, however many times it failed.
const retryTimers = new Map();
function scheduleRetry(fn) {
  if (retryTimers.has(fn)) return;
  retryTimers.set(fn, setTimeout(() => { retryTimers.delete(fn); fn(); }, RETRY_MS));
}

// -- fleet --------------------------------------------------------------------------------------
function fleetRobots() { return (state.status && state.status.robots) || []; }

function hasFleet() { return fleetRobots().length > 0; }

function chosenRobot() { return hasFleet() ? $("robot").value : ""; }

function robotStateClass(r) { return `robot-${ROBOT_STATES.includes(r.state) ? r.state : "unknown"}`; }

// The robot field of a request: only with a fleet ("" = the nearest free robot), so a lone
// robot's requests stay as they were.
function robotField(robot) { return hasFleet() ? { robot } : {}; }

function populateRobots() {
  const names = fleetRobots().map((r) => r.name);
  const select = $("robot");
  const key = JSON.stringify(names);
  if (select.dataset.key !== key) {  // not on every poll: it would close an open list
    select.dataset.key = key;
    const keep = select.value;
    select.replaceChildren(new Option("nearest free robot", ""),
                           ...names.map((n) => new Option(n, n, false, n === keep)));
  }
  $("robot-choice").hidden = !names.length;
  $("fleet-legend").hidden = !names.length;
  $("lone-robot").hidden = Boolean(names.length);
  $("robot-heading").textContent = names.length ? "Robots" : "Robot";
}

function robotText(r) {
  const parts = [r.state + (r.detail ? ` (${r.detail})` : "")];
  if (r.room) parts.push(`in ${r.room}`);
  if (r.goal_room) parts.push(`to ${roomLabel(state.roomsById[r.goal_room] || { name: r.goal_room })}`);
  if (r.holding) parts.push(`holds ${r.holding}`);
  const nav = r.navigation || {};
  if (nav.message && !["idle", "active"].includes(nav.state)) parts.push(`last goal ${nav.state}: ${nav.message}`);
  return parts.join(", ");
}

function showFleet() {
  const robots = fleetRobots();
  $("fleet-list").hidden = !robots.length;
  $("fleet-list").replaceChildren(...robots.map((r) => {
    const li = document.createElement("li");
    li.dataset.robot = r.name;
    const swatch = document.createElement("i");
    swatch.className = `swatch ${robotStateClass(r)}`;
    const name = document.createElement("strong");
    name.textContent = r.name;
    li.append(swatch, name, `: ${robotText(r)}`);
    return li;
  }));
  const held = (state.status && state.status.reservations) || [];
  $("reservations").hidden = !held.length;
  $("reservations").textContent = held.length
    ? "Narrow passages held: " + held.map((h) => `${h.link} by ${h.robot}`).join(", ") : "";
}

// What drawFleet drew from: the status poll redraws only when it changed.
function fleetDrawKey() { return JSON.stringify([fleetRobots(), state.storey, Boolean(state.bounds)]); }

// Each robot with a pose, its name and the rooms its route still crosses (a dashed line from
// the robot through their centres), in its state's colour; the grid's storey only.
function drawFleet() {
  state.fleetKey = fleetDrawKey();
  const layer = $("fleet-layer");
  layer.replaceChildren();
  if (!state.bounds || !onActiveStorey()) return;
  const placed = fleetRobots().filter((r) => Number.isFinite(r.x) && Number.isFinite(r.y));
  for (const r of placed) {
    const centres = (r.route_rooms || []).map((id) => state.roomsById[id]).filter(Boolean).map((room) => room.center);
    if (centres.length) {
      svg("polyline", { points: pointsAttr([[r.x, r.y], ...centres]), class: `fleet-route ${robotStateClass(r)}`,
                        "data-robot": r.name }, layer);
    }
  }
  for (const r of placed) {
    const deg = -(Number.isFinite(r.yaw) ? r.yaw : 0) * 180 / Math.PI;  // minus: the SVG y axis points south
    const g = svg("g", { class: `fleet-robot ${robotStateClass(r)}`, "data-robot": r.name,
                         transform: `translate(${fmt(X(r.x), 3)} ${fmt(Y(r.y), 3)})` }, layer);
    const body = svg("g", { transform: `rotate(${fmt(deg, 1)})` }, g);
    svg("circle", { r: 0.6 }, body);
    svg("line", { x1: 0, y1: 0, x2: 0.95, y2: 0 }, body);
    svg("text", { x: 0.8, y: -0.7, class: "fleet-label" }, g).textContent = r.name;
    svg("title", {}, g).textContent = `${r.name}: ${robotText(r)}`;
  }
}

// -- loading ------------------------------------------------------------------------------------
async function loadAll() {
  if (state.loading) return;
  state.loading = true;
  try {
    await loadWeights();
    await loadBuilding();
    await loadMap();
  } finally {
    state.loading = false;
  }
}

function loadIfMissing() {
  if (!state.building) loadAll();
}

async function loadBuilding() {
  try {
    const b = await api("GET", "/api/building");
    const live = state.status && state.status.active_storey;
    if (live) b.active_storey = live;  // /birs/storey, as the status polled last said it: fresher
    state.building = b;
    state.roomsById = Object.fromEntries(b.rooms.map((r) => [r.id, r]));
    $("building-name").textContent = b.name || "";
    populateStoreys();
    computeBounds();
    showStorey();
    return true;
  } catch (e) {
    showMessage(e.message);
    scheduleRetry(loadIfMissing);  // the stack may come up later
    return false;
  }
}

async function loadMap() {
  if (state.mapLoading) return;
  state.mapLoading = true;
  try {
    state.mapMeta = await api("GET", "/api/map");
    drawMapImage();
  } catch (e) {
    scheduleRetry(loadMap);  // the map may not be published yet; the rooms still show
  } finally {
    state.mapLoading = false;
  }
}

async function loadWeights() {
  try {
    const w = await api("GET", "/api/weights");
    state.weights = w.weights;
    state.weightNames = w.names;
    buildWeightsForm();
    return true;
  } catch (e) {
    showMessage(e.message);
    return false;
  }
}

// -- storeys ------------------------------------------------------------------------------------
function populateStoreys() {
  const names = storeyNames();
  // keep the supervisor's choice across reloads; start on the storey the robot is on
  if (!names.includes(state.storey)) state.storey = state.building.active_storey || names[0];
  const active = state.building.active_storey || "";
  $("storey").replaceChildren(...names.map((name) => new Option(
    storeyLabel(name) + (name === active ? " (robot)" : ""), name, false, name === state.storey)));
}

function showStorey() {
  state.storey = $("storey").value;
  state.rooms = state.building.rooms.filter((r) => r.storey === state.storey)
    .sort((a, c) => roomLabel(a).localeCompare(roomLabel(c)));
  const note = $("storey-note");
  note.hidden = onActiveStorey();
  note.textContent = note.hidden ? "" : `Storey ${storeyLabel(state.storey)}: outlines only — the robot and its map `
    + `are on storey ${storeyLabel(state.building.active_storey)}`;
  populateRooms();
  drawMapImage();
  drawBuilding();
  drawRobot(state.status && state.status.pose);
  drawFleet();
  showStoreyTools();
}

// -- rooms --------------------------------------------------------------------------------------
function populateRooms() {
  const query = $("room-search").value.trim().toLowerCase();
  const dest = $("destination");
  const selected = dest.value;
  dest.replaceChildren();
  for (const room of state.rooms) {
    const text = optionText(room);
    if (query && !`${text} ${room.id}`.toLowerCase().includes(query)) continue;
    dest.append(new Option(text, room.id, false, room.id === selected));
  }
  const start = $("start-room");
  const startKey = JSON.stringify([state.storey, state.rooms.map((r) => r.id)]);
  if (start.dataset.key !== startKey) {  // not on every search keystroke: it would reset the choice
    start.dataset.key = startKey;
    const keep = start.value;
    start.replaceChildren(new Option("the robot's room", ""));
    for (const room of state.rooms) start.append(new Option(optionText(room), room.id, false, room.id === keep));
  }
}

function destination() { return $("destination").value; }

function selectRoom(id) {
  if (!state.roomsById[id]) return;
  if (![...$("destination").options].some((o) => o.value === id)) {
    $("room-search").value = "";
    populateRooms();
  }
  $("destination").value = id;
  showAttributes();
}

function scanClass(room) {
  const w = state.weights || { scan_recent_below_days: 7, scan_old_above_days: 14 };
  const age = room.scan_age_days;
  if (age === null || age === undefined) return "scan-old";
  if (age < w.scan_recent_below_days) return "scan-recent";
  if (age > w.scan_old_above_days) return "scan-old";
  return "scan-medium";
}

function liveEquipment() {
  // the database's estimate wins: a live fit the planner server did not take is not better
  const items = {};
  for (const q of (state.status && state.status.equipment) || []) items[q.id] = q;
  for (const q of (state.building && state.building.equipment) || []) items[q.id] = q;
  return Object.values(items);
}

function equipmentText(q) {
  const quality = q.quality ? `, ${q.quality}${q.sd_m != null ? ` ±${fmt(q.sd_m, 2)} m` : ""}` : "";
  const ranges = q.n_ranges ? `, ${q.n_ranges} ranges` : "";
  return `${q.id} (${q.name || "unnamed"}${quality}${ranges})`;
}

function liveChanges() {
  const live = state.status && state.status.changes;
  return live && live.length ? live : (state.building && state.building.changes) || [];
}

function showAttributes() {
  const room = state.roomsById[destination()];
  for (const el of document.querySelectorAll(".room")) el.classList.toggle("selected", room && el.dataset.roomId === room.id);
  const set = (id, text, cls = "") => { $(id).textContent = text; $(id).className = cls; };
  if (!room) {
    for (const id of ["attr-name", "attr-area", "attr-walls", "attr-last-scan", "attr-coverage", "attr-hazard", "attr-activity", "attr-equipment"]) set(id, "–");
    return;
  }
  set("attr-name", optionText(room));
  set("attr-area", `${fmt(room.area_m2, 1)} m²`);
  set("attr-walls", (room.wall_materials.join(", ") || "unknown")
      + (room.has_curtain_wall ? " (curtain wall: the lidar sees through it)" : ""));
  set("attr-last-scan", room.last_scan
      ? `${room.last_scan.slice(0, 10)} (${fmt(room.scan_age_days, 1)} days ago)` : "never scanned",
      scanClass(room) === "scan-old" ? "hazard-high" : "");
  set("attr-coverage", room.coverage === null || room.coverage === undefined
      ? "not measured" : `${Math.round(100 * room.coverage)} % of its floor seen`);
  set("attr-hazard", room.hazard_level, room.hazard_level === "high" ? "hazard-high" : "");
  set("attr-activity", room.construction_activity || "none");
  const equipment = new Map(room.equipment_ids.map((id) => [id, id]));  // id -> what to show
  const known = Object.fromEntries(liveEquipment().map((q) => [q.id, q]));
  for (const q of Object.values(known)) if (q.room_id === room.id) equipment.set(q.id, q.id);
  for (const id of equipment.keys()) if (known[id]) equipment.set(id, equipmentText(known[id]));
  set("attr-equipment", equipment.size ? [...equipment.values()].join(", ") : "none");
}

// -- map ----------------------------------------------------------------------------------------
function svg(tag, attrs, parent) {
  const el = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs || {})) el.setAttribute(k, v);
  if (parent) parent.append(el);
  return el;
}

// Of every storey, so that the view does not move when the supervisor switches storeys.
function computeBounds() {
  let minx = Infinity, miny = Infinity, maxx = -Infinity, maxy = -Infinity;
  for (const room of state.building.rooms) {
    for (const [x, y] of room.footprint) {
      minx = Math.min(minx, x); maxx = Math.max(maxx, x); miny = Math.min(miny, y); maxy = Math.max(maxy, y);
    }
  }
  if (!isFinite(minx)) { minx = 0; miny = 0; maxx = 10; maxy = 10; }
  const m = 1.0;
  state.bounds = { minx: minx - m, maxx: maxx + m, miny: miny - m, maxy: maxy + m };
  const b = state.bounds;
  state.baseView = { x: b.minx, y: 0, w: b.maxx - b.minx, h: b.maxy - b.miny };
  setView(state.baseView);
}

// SVG y grows downwards; the map's y grows north.
const X = (x) => x;
const Y = (y) => state.bounds.maxy - y;
const pointsAttr = (pts) => pts.map(([x, y]) => `${fmt(X(x), 3)},${fmt(Y(y), 3)}`).join(" ");

// The grid as an overview picture (shrunk on large floors) and, once the view is zoomed in
// past the overview's resolution, the full-resolution tiles in view (loaded as they are needed).
function drawMapImage() {
  const layer = $("map-image-layer");
  layer.replaceChildren();
  const m = state.mapMeta;
  if (!m || !state.bounds || !mapOnShownStorey()) { updateTiles(); return; }  // the grid is of one storey
  const ov = m.overview;
  const w = ov.width * ov.scale * m.resolution, h = ov.height * ov.scale * m.resolution;
  svg("image", { id: "map-image", href: m.image, x: X(m.origin[0]), y: Y(m.origin[1] + h), width: w, height: h,
                 preserveAspectRatio: "none", opacity: 0.8 }, layer);
  updateTiles();
}

function updateTiles() {
  const layer = $("map-tiles-layer"), m = state.mapMeta, t = m && m.tiles;
  const ctm = $("map").getScreenCTM();
  const pxPerMetre = ctm ? Math.abs(ctm.a) : 0;
  const overviewPxPerMetre = t ? 1 / (m.overview.scale * m.resolution) : Infinity;
  const wanted = new Set();
  if (t && state.view && mapOnShownStorey() && pxPerMetre > 1.2 * overviewPxPerMetre) {
    const size = t.cells * m.resolution, v = state.view;
    const x0 = v.x - m.origin[0], x1 = x0 + v.w;
    const y1 = state.bounds.maxy - v.y - m.origin[1], y0 = y1 - v.h;  // view's top and bottom, world y from the origin
    for (let row = Math.max(0, Math.floor(y0 / size)); row <= Math.min(t.rows - 1, Math.floor(y1 / size)); row++) {
      for (let col = Math.max(0, Math.floor(x0 / size)); col <= Math.min(t.cols - 1, Math.floor(x1 / size)); col++) {
        const key = `${t.url}&row=${row}&col=${col}`;
        wanted.add(key);
        if (state.tileImages.has(key)) continue;
        const tw = Math.min(t.cells, m.width - col * t.cells) * m.resolution;
        const th = Math.min(t.cells, m.height - row * t.cells) * m.resolution;
        const wx = m.origin[0] + col * size, wy = m.origin[1] + row * size + th;
        state.tileImages.set(key, svg("image", { href: key, x: X(wx), y: Y(wy), width: tw, height: th,
                                                 preserveAspectRatio: "none", opacity: 0.8, class: "map-tile" }, layer));
      }
    }
  }
  for (const [key, el] of state.tileImages) {
    if (!wanted.has(key)) { el.remove(); state.tileImages.delete(key); }
  }
}

// -- zoom and pan ---------------------------------------------------------------------------------
function setView(v) {
  state.view = v;
  $("map").setAttribute("viewBox", `${fmt(v.x, 3)} ${fmt(v.y, 3)} ${fmt(v.w, 3)} ${fmt(v.h, 3)}`);
  updateTiles();
}

function svgPoint(clientX, clientY) {
  const ctm = $("map").getScreenCTM();
  if (!ctm) return null;
  return new DOMPoint(clientX, clientY).matrixTransform(ctm.inverse());
}

// Zoom by ``factor`` (< 1: in) about the SVG point ``p`` (default: the view's centre); from the
// whole building down to about 5 m across.
function zoomBy(factor, p) {
  const v = state.view, base = state.baseView;
  if (!v || !base) return;
  const w = Math.min(base.w, Math.max(5, v.w * factor)), k = w / v.w;
  const c = p || { x: v.x + v.w / 2, y: v.y + v.h / 2 };
  setView(clampView({ x: c.x - (c.x - v.x) * k, y: c.y - (c.y - v.y) * k, w, h: v.h * k }));
}

function clampView(v) {  // keep some of the building in sight
  const b = state.baseView;
  return { ...v, x: Math.min(Math.max(v.x, b.x - v.w / 2), b.x + b.w - v.w / 2),
           y: Math.min(Math.max(v.y, b.y - v.h / 2), b.y + b.h - v.h / 2) };
}

function centreOn(room) {  // a room chosen in the list, outside a zoomed-in view, comes into sight
  const v = state.view;
  if (!v || !room || v.w >= state.baseView.w) return;
  const cx = X(room.center[0]), cy = Y(room.center[1]);
  if (cx > v.x && cx < v.x + v.w && cy > v.y && cy < v.y + v.h) return;
  setView(clampView({ ...v, x: cx - v.w / 2, y: cy - v.h / 2 }));
}

function wireZoomAndPan() {
  const map = $("map");
  let drag = null, dragged = false;
  map.addEventListener("wheel", (e) => {
    e.preventDefault();
    zoomBy(e.deltaY > 0 ? 1.25 : 0.8, svgPoint(e.clientX, e.clientY));
  }, { passive: false });
  map.addEventListener("pointerdown", (e) => {
    if (e.button !== 0) return;
    drag = { x: e.clientX, y: e.clientY, view: state.view, id: e.pointerId };
    dragged = false;
  });
  map.addEventListener("pointermove", (e) => {
    if (!drag || e.pointerId !== drag.id) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    if (!dragged && Math.hypot(dx, dy) < 5) return;  // a click, not a drag
    if (!dragged) { dragged = true; map.setPointerCapture(e.pointerId); map.classList.add("panning"); }
    const ctm = map.getScreenCTM(), k = ctm ? 1 / Math.abs(ctm.a) : 0;
    setView(clampView({ ...drag.view, x: drag.view.x - dx * k, y: drag.view.y - dy * k }));
  });
  const end = () => { drag = null; map.classList.remove("panning"); };
  map.addEventListener("pointerup", end);
  map.addEventListener("pointercancel", end);
  // a drag ends with a click on whatever is under the pointer: it must not select a room (nor
  // pick a spot: storey.js's click listener comes after this one)
  map.addEventListener("click", (e) => { if (dragged) { e.stopImmediatePropagation(); dragged = false; } }, true);
  map.addEventListener("dblclick", () => setView(state.baseView));
  $("zoom-in").addEventListener("click", () => zoomBy(0.5));
  $("zoom-out").addEventListener("click", () => zoomBy(2));
  $("zoom-reset").addEventListener("click", () => setView(state.baseView));
  window.addEventListener("resize", updateTiles);
}

function drawBuilding() {
  const rooms = $("rooms-layer"), labels = $("labels-layer");
  rooms.replaceChildren();
  labels.replaceChildren();
  for (const room of state.rooms) {
    const poly = svg("polygon", { points: pointsAttr(room.footprint), class: `room ${scanClass(room)}`,
                                  "data-room-id": room.id }, rooms);
    svg("title", {}, poly).textContent = `${optionText(room)}: last scan ${room.last_scan ? room.last_scan.slice(0, 10) : "never"}, hazard ${room.hazard_level}`;
    poly.addEventListener("click", () => selectRoom(room.id));
    const [cx, cy] = room.center;
    const high = room.hazard_level === "high";
    if (high) svg("polygon", { points: pointsAttr(room.footprint), class: "hazard-overlay" }, rooms);
    const xs = room.footprint.map((p) => p[0]), ys = room.footprint.map((p) => p[1]);
    const tall = Math.max(...ys) - Math.min(...ys) > 2 * (Math.max(...xs) - Math.min(...xs));
    // labels of tall narrow rooms (corridors) run along them, so they stay inside
    const g = svg("g", tall ? { transform: `rotate(-90 ${fmt(X(cx), 3)} ${fmt(Y(cy), 3)})` } : {}, labels);
    const code = svg("text", { x: X(cx), y: Y(cy), class: "room-label" + (high ? " hazard-label" : "") }, g);
    code.textContent = (high ? "⚠ " : "") + room.name;
    if (room.long_name && room.long_name !== room.name) {
      const long = svg("text", { x: X(cx), y: Y(cy) + 0.75, class: "room-label", "font-size": "0.5" }, g);
      long.textContent = room.long_name;
    }
  }
  drawLinks();
  drawTransitions();
  drawExtras();
  drawRoute();
  drawCampaign();
  showAttributes();
}

// Doors as small squares, door-less passages as a green line across their width.
function drawLinks() {
  const layer = $("links-layer");
  layer.replaceChildren();
  for (const d of state.building.doors || []) {
    if (d.storey !== state.storey) continue;
    const mark = svg("rect", { x: X(d.center[0]) - 0.25, y: Y(d.center[1]) - 0.25, width: 0.5, height: 0.5,
                               class: "door-mark", "data-door-id": d.id }, layer);
    svg("title", {}, mark).textContent = `door ${d.name}`;
  }
  for (const p of state.building.passages || []) {
    if (p.storey !== state.storey) continue;
    const [cx, cy] = p.center, [nx, ny] = p.normal;
    const half = Math.max(p.width, 0.4) / 2;  // still visible when the width is unknown
    const [tx, ty] = [-ny * half, nx * half];  // along the boundary: normal to the crossing direction
    const line = svg("line", { x1: X(cx - tx), y1: Y(cy - ty), x2: X(cx + tx), y2: Y(cy + ty), class: "passage-line",
                               "data-passage-id": p.id }, layer);
    const rooms = [p.room_a, p.room_b].map((id) => (state.roomsById[id] ? roomLabel(state.roomsById[id]) : id));
    svg("title", {}, line).textContent = `${passageKindLabel(p.kind)} ${p.name}: ${fmt(p.width)} m wide, `
      + `between ${rooms.join(" and ")}`;
  }
}

function drawExtras() {
  const eq = $("equipment-layer"), ch = $("changes-layer");
  eq.replaceChildren();
  ch.replaceChildren();
  if (!state.bounds) return;
  for (const c of liveChanges()) {
    if (!onShownStorey(c.room_id)) continue;
    const [sx, sy] = [Math.max(c.size[0], 0.2), Math.max(c.size[1], 0.2)];
    const r = svg("rect", { x: X(c.center[0] - sx / 2), y: Y(c.center[1] + sy / 2), width: sx, height: sy,
                            class: "change-mark", "data-change-id": c.id }, ch);
    svg("title", {}, r).textContent = `map change ${c.id}: ${c.kind.replace("_", " ")}`;
  }
  for (const q of liveEquipment()) {
    if (!onShownStorey(q.room_id)) continue;
    const g = svg("g", { class: "equipment", "data-equipment-id": q.id }, eq);
    svg("rect", { x: X(q.position[0]) - 0.3, y: Y(q.position[1]) - 0.3, width: 0.6, height: 0.6, class: "equipment-mark" }, g);
    const t = svg("text", { x: X(q.position[0]) + 0.45, y: Y(q.position[1]) + 0.25, class: "equipment-label" }, g);
    t.textContent = q.name || q.id;
    svg("title", {}, g).textContent = equipmentText(q);
  }
}

function drawRoute() {
  const layer = $("route-layer");
  layer.replaceChildren();
  if (!state.bounds) return;
  const live = state.status && state.status.route;
  if (live && live.length > 1 && onActiveStorey()) {  // the robot drives it
    svg("polyline", { id: "live-route-line", points: pointsAttr(live) }, layer);
  }
  const route = state.route;
  if (!route || !route.waypoints.length || route.storey !== state.storey) return;
  svg("polyline", { id: "route-line", points: pointsAttr(route.waypoints) }, layer);
  for (const step of route.semantic_path) {
    if (step.kind !== "passage" || !step.position) continue;
    svg("circle", { cx: X(step.position[0]), cy: Y(step.position[1]), r: 0.65, class: "route-passage",
                    "data-passage-id": step.id }, layer);
  }
  route.waypoints.forEach(([x, y], i) => {
    svg("circle", { cx: X(x), cy: Y(y), r: 0.45, class: "waypoint" }, layer);
    svg("text", { x: X(x), y: Y(y) + 0.25, class: "waypoint-label" }, layer).textContent = String(i + 1);
  });
}

function drawRobot(pose) {
  const layer = $("robot-layer");
  if (!pose || !state.bounds || !onActiveStorey()) { layer.replaceChildren(); return; }
  let g = $("robot-marker");
  if (!g) {
    g = svg("g", { id: "robot-marker" }, layer);
    svg("circle", { r: 0.7 }, g);
    svg("line", { x1: 0, y1: 0, x2: 1.1, y2: 0 }, g);
  }
  const deg = -pose.yaw * 180 / Math.PI;  // minus: the SVG y axis points south
  g.setAttribute("transform", `translate(${fmt(X(pose.x), 3)} ${fmt(Y(pose.y), 3)}) rotate(${fmt(deg, 1)})`);
}

// -- route --------------------------------------------------------------------------------------
function stepText(step) {
  return step.kind === "passage" ? `${step.name} (${passageKindLabel(step.passage_kind)})` : step.name;
}

function showRoute(route) {
  state.route = route;
  $("route-text").textContent = route.semantic_path.map(stepText).join(" → ");
  $("total-weight").textContent = fmt(route.total_weight);
  const warn = $("route-warning");
  warn.hidden = !route.warning;
  warn.textContent = route.warning
    ? `Crosses high-hazard room(s): ${route.hazard_rooms.join(", ")}. Moving needs your confirmation.` : "";
  $("route-message").textContent = route.message;
  drawRoute();
}

async function planRoute() {
  const goal = destination();
  if (!goal) { showMessage("choose a destination room first"); return null; }
  try {
    const route = await api("POST", "/api/plan", { start: $("start-room").value, goal, ...robotField(chosenRobot()) });
    showRoute(route);
    showMessage(`route to ${roomLabel(state.roomsById[goal] || { name: goal })}`
                + (route.robot ? ` for ${route.robot}` : "") + `: total weight ${fmt(route.total_weight)}`
                + (route.warning ? " (hazardous)" : ""), route.warning ? "error" : "info");
    return route;
  } catch (e) {
    showMessage(e.message);
    return null;
  }
}

// -- weights ------------------------------------------------------------------------------------
function buildWeightsForm() {
  const form = $("weights-form");
  form.replaceChildren();
  const groups = WEIGHT_GROUPS.map(([title, names]) => [title, names.filter((n) => state.weightNames.includes(n))]);
  groups.push(["Other", state.weightNames.filter((n) => !WEIGHT_GROUPS.some(([, names]) => names.includes(n)))]);
  for (const [title, names] of groups) {
    if (!names.length) continue;
    const set = document.createElement("fieldset");
    const legend = document.createElement("legend");
    legend.textContent = title;
    set.append(legend);
    for (const name of names) {
      const [label, unit] = WEIGHT_LABELS[name] || [name, ""];
      const row = document.createElement("div");
      row.className = "weight-row";
      const l = document.createElement("label");
      l.htmlFor = `weight-${name}`;
      l.textContent = label;
      l.title = name;
      const input = document.createElement("input");
      Object.assign(input, { id: `weight-${name}`, name, type: "text", inputMode: "decimal", autocomplete: "off" });
      input.value = String(state.weights[name]);
      input.addEventListener("input", () => markWeight(input, checkWeight(input).error));
      const u = document.createElement("span");
      u.className = "unit";
      u.textContent = unit;
      row.append(l, input, u);
      set.append(row);
    }
    form.append(set);
  }
}

function checkWeight(input) {
  const text = input.value;
  if (/^\s*-/.test(text) && NUMBER_RE.test(text.replace("-", ""))) {
    return { error: `weight ${input.name} must be a number >= 0, got ${text.trim()}` };
  }
  if (!NUMBER_RE.test(text)) {
    return { error: `weight ${input.name} must be a number >= 0, got "${text}" (not a number)` };
  }
  const value = Number(text);
  if (!isFinite(value)) return { error: `weight ${input.name} must be a finite number, got ${text.trim()}` };
  return { value };
}

function markWeight(input, error) {
  input.classList.toggle("invalid", Boolean(error));
  input.setAttribute("aria-invalid", error ? "true" : "false");
  input.title = error || "";
}

async function saveWeights() {
  const values = {};
  let first = null;
  for (const name of state.weightNames) {
    const input = $(`weight-${name}`);
    const { value, error } = checkWeight(input);
    markWeight(input, error);
    if (error && !first) first = { input, error };
    values[name] = value;
  }
  if (first) {
    showMessage(`not saved: ${first.error}`);
    first.input.focus();
    return false;
  }
  try {
    const r = await api("POST", "/api/weights", { weights: values });
    state.weights = r.weights;
    showMessage(r.message, "info");
    await loadBuilding();  // scan-age colours follow the thresholds
    return true;
  } catch (e) {
    showMessage(`not saved: ${e.message}`);
    for (const name of state.weightNames) if (e.message.includes(name)) markWeight($(`weight-${name}`), e.message);
    return false;
  }
}

// -- navigation ---------------------------------------------------------------------------------
async function moveRobot() {
  const goal = destination();
  if (!goal) { showMessage("choose a destination room first"); return; }
  const route = await planRoute();  // always decide on a fresh route
  if (!route) return;
  // a fleet: send the robot the route (and its hazards) was planned for, not a new nearest one
  if (route.warning) { openHazardModal(goal, route); return; }
  await sendGoal(goal, false, route.robot || "");
}

async function sendGoal(goal, confirmHazard, robot) {
  const fleetFields = hasFleet() ? { robot, share_room: $("share-room").checked } : {};
  try {
    const r = await api("POST", "/api/navigate", { room: goal, confirm_hazard: confirmHazard, ...fleetFields });
    state.navStartRemaining = null;
    const name = roomLabel(state.roomsById[goal] || { name: goal });
    const confirmed = confirmHazard ? " (hazard confirmed by the supervisor)" : "";
    showMessage(`${r.robot || "robot"} moving to ${name}${confirmed}`, "info");
  } catch (e) {
    showMessage(e.message);
  }
}

// A fleet's Cancel stops the chosen robot, or with "nearest free robot", the last one sent.
function cancelTarget() {
  if (!hasFleet()) return "";
  return chosenRobot() || ((state.status && state.status.navigation) || {}).robot || "";
}

// Cancel is offered while the goal it would cancel runs.
function updateCancelButton() {
  const nav = hasFleet() ? (fleetRobots().find((r) => r.name === cancelTarget()) || {}).navigation
    : state.status && state.status.navigation;
  $("cancel").disabled = !(nav && nav.state === "active");
}

async function cancelGoal() {
  const robot = cancelTarget();
  if (hasFleet() && !robot) { showMessage("choose the robot whose goal to cancel"); return; }
  try {
    const r = await api("POST", "/api/cancel", robotField(robot));
    showMessage(r.message, "info");
  } catch (e) {
    showMessage(e.message);
  }
}

async function exportFindings() {
  const list = $("export-files");
  list.replaceChildren();
  try {
    showMessage("exporting the findings…", "info");
    const r = await api("POST", "/api/export", {});
    for (const f of r.files) {  // links the supervisor clicks: each one downloads its file
      const a = document.createElement("a");
      a.href = f.url;
      a.download = f.name;
      a.textContent = f.name;
      const li = document.createElement("li");
      li.appendChild(a);
      list.appendChild(li);
    }
    showMessage(r.message.split("\n").join("; "), "info");
  } catch (e) {
    showMessage(e.message);
  }
}

function modalOpen() { return !$("hazard-modal").hidden; }

function openHazardModal(goal, route) {
  state.pendingHazardGoal = goal;
  state.pendingHazardRobot = route.robot || "";
  $("hazard-goal").textContent = roomLabel(state.roomsById[goal] || { name: goal });
  $("hazard-rooms").replaceChildren(...route.hazard_rooms.map((name) => {
    const li = document.createElement("li");
    li.textContent = name;
    return li;
  }));
  $("hazard-modal").hidden = false;
  $("hazard-cancel").focus();  // the safe choice has the focus
}

function closeHazardModal(confirmed) {
  const goal = state.pendingHazardGoal;
  state.pendingHazardGoal = null;
  $("hazard-modal").hidden = true;
  if (confirmed && goal) return sendGoal(goal, true, state.pendingHazardRobot);
  showMessage("not moving: the hazardous route was not confirmed", "info");
}

// -- status -------------------------------------------------------------------------------------
function setStack(ok, text) {
  const el = $("stack-state");
  el.textContent = ok ? "stack running" : text || "stack not running";
  el.className = ok ? "stack-ok" : "stack-down";
}

function showStatus(s) {
  state.status = s;
  const pose = $("pose");
  if (s.pose && !(Number.isFinite(s.pose.x) && Number.isFinite(s.pose.y))) {
    s.pose_error = "the localization gave a non-finite pose";
    s.pose = null;
  }
  if (s.pose) {
    s.pose.yaw = Number.isFinite(s.pose.yaw) ? s.pose.yaw : 0;
    pose.textContent = `x ${s.pose.x.toFixed(2)} m, y ${s.pose.y.toFixed(2)} m, heading ${Math.round(s.pose.yaw * 180 / Math.PI)}°`;
    pose.dataset.x = s.pose.x;
    pose.dataset.y = s.pose.y;
  } else {
    pose.textContent = `unknown${s.pose_error ? ` (${s.pose_error})` : ""}`;
    delete pose.dataset.x;
    delete pose.dataset.y;
  }
  drawRobot(s.pose);
  $("robot-room").textContent = s.room || "–";
  populateRobots();
  showFleet();
  if (fleetDrawKey() !== state.fleetKey) drawFleet();

  const nav = s.navigation || { state: "idle" };  // a fleet: the last goal sent, of nav.robot
  const fb = nav.feedback;
  const active = nav.state === "active";
  const who = nav.robot ? `${nav.robot}: ` : "";
  let text = nav.state;
  if (active) text = `${who}driving to ${nav.goal_label || nav.goal}`;
  else if (nav.message && nav.state !== "idle") text = `${who}${nav.state}: ${nav.message}`;
  $("nav-state").textContent = text;
  $("nav-state").dataset.state = nav.state;
  updateCancelButton();
  const bar = $("progress-bar");
  if (active && fb) {
    if (state.navStartRemaining === null || fb.distance_remaining_m > state.navStartRemaining) {
      state.navStartRemaining = Math.max(fb.distance_remaining_m, 0.01);
    }
    bar.value = Math.min(1, Math.max(0, 1 - fb.distance_remaining_m / state.navStartRemaining));
    $("progress-text").textContent = `waypoint ${fb.waypoint_index + 1}/${fb.waypoint_count}: next ${fb.next_waypoint}, `
      + `${fb.distance_remaining_m.toFixed(1)} m left, in ${fb.current_room || "?"}`;
  } else if (nav.state === "succeeded") {
    bar.value = 1;
    $("progress-text").textContent = "";
  } else if (!active) {
    $("progress-text").textContent = "";
  }
  if (nav.seq !== state.navSeq) {  // a goal ended: say how, once
    if (state.navSeq !== null && !active && nav.state === "aborted") showMessage(`${nav.robot || "robot"} stopped: ${nav.message}`);
    if (!active) state.navSeq = nav.seq;
  }
  showCampaignStatus(s.campaign);
  followStorey(s);
  showLiftRequests(s.lift_requests || []);
  const key = JSON.stringify([s.equipment, s.changes, s.route]);
  if (key !== state.liveExtrasKey) {
    state.liveExtrasKey = key;
    drawExtras();
    drawRoute();
  }
}

async function pollStatus() {
  try {
    const s = await api("GET", "/api/status");
    showStatus(s);
    setStack(s.stack.ok, s.stack.message);
    if (s.stack.ok && !state.building && !state.loading) scheduleRetry(loadIfMissing);
  } catch (e) {
    setStack(false, e.message);
  } finally {
    setTimeout(pollStatus, POLL_MS);
  }
}

// -- wiring -------------------------------------------------------------------------------------
function guarded(fn) {
  return (...args) => { if (!modalOpen()) fn(...args); };  // the modal blocks everything else
}

function init() {
  $("room-search").addEventListener("input", () => { populateRooms(); showAttributes(); });
  $("room-search").addEventListener("keydown", (e) => {
    if (e.key === "Enter" && $("destination").options.length) {
      $("destination").value = $("destination").options[0].value;
      showAttributes();
    }
  });
  $("destination").addEventListener("change", () => { showAttributes(); centreOn(state.roomsById[destination()]); });
  wireZoomAndPan();
  $("storey").addEventListener("change", () => { state.storeyPickedAt = Date.now(); showStorey(); });
  $("plan").addEventListener("click", guarded(planRoute));
  $("replan").addEventListener("click", guarded(planRoute));
  $("move").addEventListener("click", guarded(moveRobot));
  $("cancel").addEventListener("click", guarded(cancelGoal));
  $("robot").addEventListener("change", updateCancelButton);
  $("export").addEventListener("click", guarded(exportFindings));
  wireCampaign();
  wireStorey();
  $("save-weights").addEventListener("click", guarded(saveWeights));
  $("reload-weights").addEventListener("click", guarded(async () => {
    if (await loadWeights()) showMessage("weights reloaded from the planner", "info");
  }));
  $("hazard-confirm").addEventListener("click", () => closeHazardModal(true));
  $("hazard-cancel").addEventListener("click", () => closeHazardModal(false));
  document.addEventListener("keydown", (e) => {
    if (!modalOpen()) return;
    if (e.key === "Escape") closeHazardModal(false);
    if (e.key === "Tab") {  // keep the focus inside the dialog
      e.preventDefault();
      ($(document.activeElement && document.activeElement.id === "hazard-cancel" ? "hazard-confirm" : "hazard-cancel")).focus();
    }
  });
  loadAll();
  pollStatus();
}

document.addEventListener("DOMContentLoaded", init);
