// BIRS operator GUI: storeys and lifts (loaded after app.js, whose helpers it uses: api, $, svg,
// X, Y, fmt, showMessage, state, storeyLabel, showStorey, populateStoreys, loadMap, svgPoint,
// hasFleet, chosenRobot).
// * The view follows the stack's storey (the status's active_storey, from /birs/storey): when it
//   changes, the page shows the new one, unless the supervisor chose a storey in the selector in
//   the last STOREY_HOLD_MS; the map picture is fetched again when its storey (map_storey) changes.
// * Lifts, stairs and ramps (the building's transitions) on each storey they serve: a square
//   labelled with the name; stairs, and ramps too steep, greyed (the robot cannot use them).
// * A banner per robot waiting at a lift (the status's lift_requests); when its message asks for
//   a confirmation (no lift interface: a person rides with it), "Done: the robot is on <storey>"
//   POSTs /api/lift/confirm.
// * "Robot carried to this storey": POST /api/storey with the selected storey and an optional
//   spot (typed, or picked on the map) and heading.
"use strict";

const STOREY_HOLD_MS = 30000;
// A coordinate: a plain decimal, negative too (the server also rejects NaN and infinities).
const COORDINATE_RE = /^\s*[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?\s*$/;
const TRANSITION_KIND_LABELS = { lift: "lift", stair: "stair", ramp: "ramp" };

// liftKey: what the banners were built from (rebuilt only when it changes: a button keeps its focus)
const storeyView = { liftKey: "", picking: false, requests: [] };

function transitionUsable(t) { return t.kind !== "stair" && t.passable; }

function transitionText(t) {
  const kind = TRANSITION_KIND_LABELS[t.kind] || t.kind;
  return `${kind} ${t.name || t.id}: ${t.storeys.map(storeyLabel).join(", ")}`
    + (transitionUsable(t) ? "" : " (not for the robot)") + (t.source ? ` [${t.source}]` : "");
}

// Each lift, stair and ramp of the shown storey; a lift a robot waits at is outlined.
function drawTransitions() {
  const layer = $("transitions-layer");
  layer.replaceChildren();
  if (!state.bounds || !state.building) return;
  const busy = new Set(storeyView.requests.map((r) => r.lift));
  for (const t of state.building.transitions || []) {
    if (!(t.storeys || []).includes(state.storey)) continue;
    const classes = ["transition", `transition-${t.kind}`];
    if (!transitionUsable(t)) classes.push("impassable");
    if (busy.has(t.id)) classes.push("lift-busy");
    const g = svg("g", { class: classes.join(" "), "data-transition-id": t.id }, layer);
    const [x, y] = t.position;
    svg("rect", { x: X(x) - 0.6, y: Y(y) - 0.6, width: 1.2, height: 1.2, class: "transition-mark" }, g);
    // above the square, centred: a lift often stands by an outer wall, where a label to its right is cut off
    svg("text", { x: X(x), y: Y(y) - 0.85, class: "transition-label" }, g).textContent = t.name || t.id;
    svg("title", {}, g).textContent = transitionText(t);
  }
}

// -- the stack's storey ---------------------------------------------------------------------------
function supervisorChoseStorey() { return Date.now() - state.storeyPickedAt < STOREY_HOLD_MS; }

function followStorey(s) {
  const b = state.building;
  if (!b) return;
  const active = s.active_storey;
  if (active && active !== (b.active_storey || "")) {
    b.active_storey = active;
    const stay = state.storey !== active && supervisorChoseStorey();
    if (!stay) state.storey = active;  // populateStoreys selects state.storey
    populateStoreys();
    showStorey();
    const change = s.storey_change;
    const lift = change && change.storey === active && change.transition
      ? (b.transitions || []).find((t) => t.id === change.transition) : null;
    const how = change && change.storey === active
      ? (change.transition ? ` (lift ${lift ? lift.name : change.transition})` : " (carried)") : "";
    showMessage(`${(change && change.robot) || "the robot"} is on storey ${storeyLabel(active)} now${how}`
                + (stay ? `; still showing ${storeyLabel(state.storey)}, as you chose` : ""), "info");
  }
  if (state.mapMeta && (s.map_storey || "") !== (state.mapMeta.storey || "")) loadMap();  // the new storey's grid
}

// -- lift requests ----------------------------------------------------------------------------------
function liftRequestText(r) {
  return r.message || `${r.robot || "the robot"} at lift ${r.lift_name} on ${storeyLabel(r.from_storey)}, `
    + `to ${storeyLabel(r.to_storey)}`;
}

function showLiftRequests(requests) {
  const key = JSON.stringify(requests.map((r) => [r.robot, r.lift, r.message, r.needs_confirmation, r.confirmed]));
  if (key === storeyView.liftKey) return;
  storeyView.liftKey = key;
  storeyView.requests = requests;
  $("lift-requests").replaceChildren(...requests.map((r) => {
    const banner = document.createElement("div");
    banner.className = "lift-request";
    banner.dataset.robot = r.robot;
    const text = document.createElement("span");
    text.className = "lift-request-text";
    text.textContent = liftRequestText(r);
    banner.append(text);
    if (r.needs_confirmation && r.confirmed) {
      const done = document.createElement("span");
      done.className = "small";
      done.textContent = `confirmed: switching the stack to ${storeyLabel(r.to_storey)}…`;
      banner.append(done);
    } else if (r.needs_confirmation) {
      const button = document.createElement("button");
      button.type = "button";
      button.className = "primary lift-confirm";
      button.textContent = `Done: ${r.robot || "the robot"} is on ${storeyLabel(r.to_storey)}`;
      button.addEventListener("click", guarded(() => confirmLift(r.robot, button)));
      banner.append(button);
    }
    return banner;
  }));
  drawTransitions();  // the lifts robots wait at
}

async function confirmLift(robot, button) {
  button.disabled = true;
  try {
    const r = await api("POST", "/api/lift/confirm", { robot });
    showMessage(r.message, "info");
  } catch (e) {
    showMessage(e.message);
    button.disabled = false;
  }
}

// -- robot carried to this storey ---------------------------------------------------------------------
function showStoreyTools() {
  $("carried-title").textContent = `Robot carried to storey ${storeyLabel(state.storey)}`;
  drawPickedSpot();
}

function openCarriedForm(open) {
  $("carried-form").hidden = !open;
  $("carried-open").setAttribute("aria-expanded", String(open));
  if (!open) setPicking(false);
  showStoreyTools();
}

function setPicking(on) {
  storeyView.picking = on;
  $("map").classList.toggle("picking", on);
  $("carried-pick").textContent = on ? "Click the spot on the map…" : "Pick on map";
}

// The spot typed or picked, while the form is open.
function drawPickedSpot() {
  const layer = $("pick-layer");
  layer.replaceChildren();
  if ($("carried-form").hidden || !state.bounds) return;
  const x = $("carried-x").value, y = $("carried-y").value;
  if (!COORDINATE_RE.test(x) || !COORDINATE_RE.test(y)) return;
  svg("circle", { id: "picked-spot", cx: X(Number(x)), cy: Y(Number(y)), r: 0.5, class: "pick-mark" }, layer);
}

// The request body of the form; an Error saying which field is wrong.
function carriedBody() {
  const body = { storey: state.storey };
  const field = (id, what) => {
    const text = $(id).value;
    if (!text.trim()) return null;
    if (!COORDINATE_RE.test(text)) throw new Error(`${what} must be a number, got "${text}"`);
    return Number(text);
  };
  const x = field("carried-x", "x (m)"), y = field("carried-y", "y (m)");
  const heading = field("carried-yaw", "heading (°)");
  if ((x === null) !== (y === null)) throw new Error("give both x and y (the robot's spot), or neither");
  if (x !== null) Object.assign(body, { x, y, yaw: (heading || 0) * Math.PI / 180 });
  else if (heading !== null) throw new Error("a heading needs the spot too: give x and y");
  if (hasFleet() && chosenRobot()) body.robot = chosenRobot();
  return body;
}

async function submitCarried() {
  let body;
  try { body = carriedBody(); } catch (err) { showMessage(err.message); return; }
  const button = $("carried-submit");
  button.disabled = true;
  try {
    const r = await api("POST", "/api/storey", body);
    showMessage(r.message, "info");
    openCarriedForm(false);
  } catch (err) {
    showMessage(err.message);  // the map server's reason, as it says it
  } finally {
    button.disabled = false;
  }
}

function wireStorey() {
  $("carried-open").addEventListener("click", guarded(() => openCarriedForm($("carried-form").hidden)));
  $("carried-close").addEventListener("click", () => openCarriedForm(false));
  $("carried-pick").addEventListener("click", () => setPicking(!storeyView.picking));
  $("carried-form").addEventListener("submit", (e) => { e.preventDefault(); guarded(submitCarried)(); });
  for (const id of ["carried-x", "carried-y"]) $(id).addEventListener("input", drawPickedSpot);
  // after app.js's listener, which stops the click that ends a drag
  $("map").addEventListener("click", (e) => {
    if (!storeyView.picking) return;
    e.stopPropagation();  // a room under the spot is not selected
    const p = svgPoint(e.clientX, e.clientY);
    if (!p || !state.bounds) return;
    $("carried-x").value = fmt(p.x, 2);
    $("carried-y").value = fmt(state.bounds.maxy - p.y, 2);  // Y() inverted
    setPicking(false);
    drawPickedSpot();
  }, true);
}
