// BIRS operator GUI: the "Scan campaign" panel (loaded after app.js, whose helpers it uses: api,
// $, svg, X, Y, pointsAttr, fmt, showMessage, state, NUMBER_RE). Preview asks
// /api/campaign/preview and draws the planned rooms on the map: shaded, numbered in visiting
// order, with their viewpoints; skipped rooms hatched. Start and Cancel post /api/campaign/start
// and /api/campaign/cancel; the progress and, once finished, the result table come with the
// status poll (its "campaign").
"use strict";

// announced: the seq of the last campaign whose end the page said (undefined: no status yet)
const campaignView = { preview: null, announced: undefined, resultKey: "", drawKey: "" };

function percent(fraction) {
  return fraction === null || fraction === undefined ? "–" : `${Math.round(100 * fraction)} %`;
}

function duration(seconds) {
  if (seconds === null || seconds === undefined) return "–";
  return seconds < 60 ? `${Math.round(seconds)} s` : `${fmt(seconds / 60, 1)} min`;
}

// The request body of the inputs; an Error saying which input is wrong.
function campaignBody(start) {
  const number = (id, what) => {
    const text = $(id).value;
    if (!NUMBER_RE.test(text)) throw new Error(`${what} must be a number >= 0, got "${text}"`);
    return Number(text);
  };
  const target = number("campaign-target", "coverage target (%)");
  if (!(target > 0 && target <= 100)) {
    throw new Error(`coverage target must be a percentage in (0, 100], got ${target}`);
  }
  const body = { older_than_days: number("campaign-age", "older than (days)"), coverage_target: target / 100,
                 confirm_hazard: $("campaign-hazard").checked, return_to_start: $("campaign-return").checked };
  if (start) body.max_duration = 60 * number("campaign-limit", "time limit (min)");
  return body;
}

async function previewCampaign() {
  let body;
  try { body = campaignBody(false); } catch (e) { showMessage(e.message); return; }
  const button = $("campaign-preview");
  button.disabled = true;
  showMessage("planning the scan campaign…", "info");
  try {
    const plan = await api("POST", "/api/campaign/preview", body);
    campaignView.preview = plan;
    showCampaignPlan(plan);
    drawCampaign();
    showMessage(plan.message || `${plan.rooms.length} room(s) to scan`, "info");
  } catch (e) {
    showMessage(e.message);
  } finally {
    button.disabled = false;
  }
}

function roomWho(r) { return r.robot ? ` (${r.robot})` : ""; }

function showCampaignPlan(plan) {
  $("campaign-plan-summary").textContent = `${plan.rooms.length} room(s) to scan in this order, about `
    + `${fmt(plan.distance_m, 0)} m and ${duration(plan.duration_s)}`
    + (plan.skipped.length ? `; ${plan.skipped.length} skipped` : "");
  $("campaign-rooms").replaceChildren(...plan.rooms.map((r) => {
    const li = document.createElement("li");
    li.dataset.roomId = r.id;
    const name = document.createElement("strong");
    name.textContent = `${r.order}. ${r.label}${roomWho(r)}`;
    li.append(name, `: ${r.why}; ${r.viewpoints.length} viewpoint(s), predicted ${percent(r.predicted)}, `
              + `about ${duration(r.time_s)}`);
    return li;
  }));
  $("campaign-skipped").replaceChildren(...plan.skipped.map((r) => {
    const li = document.createElement("li");
    li.dataset.roomId = r.id;
    li.textContent = `${r.label}: ${r.outcome} (${r.why})`;
    return li;
  }));
}

// The previewed rooms on the shown storey: shaded, a badge with the visiting order, the
// viewpoints joined in their order; skipped rooms hatched; the room being scanned outlined.
function drawCampaign() {
  const layer = $("campaign-layer");
  layer.replaceChildren();
  const plan = campaignView.preview;
  if (!plan || !state.bounds || !state.building) return;
  const live = state.status && state.status.campaign;
  const current = live && live.state === "running" ? live.room : "";
  campaignView.drawKey = JSON.stringify([current, state.storey]);
  const shown = (id) => state.roomsById[id] && state.roomsById[id].storey === state.storey;
  for (const r of plan.skipped) {
    if (!shown(r.id)) continue;
    const poly = svg("polygon", { points: pointsAttr(state.roomsById[r.id].footprint), class: "campaign-skipped",
                                  "data-room-id": r.id }, layer);
    svg("title", {}, poly).textContent = `${r.label}: ${r.outcome} (${r.why})`;
  }
  for (const r of plan.rooms) {
    if (!shown(r.id)) continue;
    const room = state.roomsById[r.id];
    const poly = svg("polygon", { points: pointsAttr(room.footprint), "data-room-id": r.id,
                                  class: "campaign-room" + (r.label === current ? " campaign-current" : "") }, layer);
    svg("title", {}, poly).textContent = `${r.order}. ${r.label}${roomWho(r)}: ${r.why}`;
    if (r.viewpoints.length > 1) svg("polyline", { points: pointsAttr(r.viewpoints), class: "campaign-path" }, layer);
    for (const [x, y] of r.viewpoints) {
      svg("circle", { cx: X(x), cy: Y(y), r: 0.3, class: "campaign-viewpoint", "data-room-id": r.id }, layer);
    }
    // above the centre, where the room's own label is
    const g = svg("g", { class: "campaign-badge", "data-room-id": r.id,
                         transform: `translate(${fmt(X(room.center[0]), 3)} ${fmt(Y(room.center[1]) - 1.4, 3)})` },
                  layer);
    svg("circle", { r: 0.65 }, g);
    svg("text", { y: 0.3, class: "campaign-order" }, g).textContent = String(r.order);
  }
}

async function startCampaign() {
  let body;
  try { body = campaignBody(true); } catch (e) { showMessage(e.message); return; }
  try {
    const r = await api("POST", "/api/campaign/start", body);
    showMessage(r.message, "info");
  } catch (e) {
    showMessage(e.message);
  }
}

async function cancelCampaign() {
  try {
    const r = await api("POST", "/api/campaign/cancel", {});
    showMessage(r.message, "info");
  } catch (e) {
    showMessage(e.message);
  }
}

function campaignStateText(c) {
  if (c.state === "running") {
    if (!c.room_index) return c.message || "the campaign server plans the campaign…";
    return `room ${c.room_index} of ${c.room_count}: ${c.room}${c.robot ? ` (${c.robot})` : ""}`
      + (c.cancel_requested ? " — cancelling" : "");
  }
  if (c.state === "finished") return `${c.campaign_id || "campaign"} ${c.outcome}: ${c.message}`;
  return c.available ? "no campaign started from this page" : "campaign server not running";
}

function showCampaignResult(c) {
  const key = JSON.stringify([c.seq, c.state]);
  if (key === campaignView.resultKey) return;
  campaignView.resultKey = key;
  const result = c.state === "finished" ? c.result : null;
  $("campaign-results").hidden = !(result && result.rooms.length);
  $("campaign-results-body").replaceChildren(...(result ? result.rooms : []).map((r) => {
    const tr = document.createElement("tr");
    tr.dataset.roomId = r.id;
    tr.dataset.outcome = r.outcome;
    for (const text of [r.label + roomWho(r), r.outcome, r.reason,
                        `${percent(r.coverage_before)} → ${percent(r.coverage_after)}`]) {
      const td = document.createElement("td");
      td.textContent = text;
      tr.append(td);
    }
    return tr;
  }));
  $("campaign-report").textContent = result
    ? `${result.rooms_done} done, ${result.rooms_not_reached} below the target, ${result.rooms_skipped} skipped; `
      + `${fmt(result.distance_m, 0)} m in ${duration(result.duration_s)}`
      + (result.report ? `; report in ${result.report}` : "") : "";
}

// The status poll's "campaign": the state line, the progress bar, the buttons, the result table.
function showCampaignStatus(c) {
  c = c || { state: "idle", available: false };
  const running = c.state === "running";
  const el = $("campaign-state");
  el.textContent = campaignStateText(c);
  el.dataset.state = c.state;
  $("campaign-start").disabled = running || !c.available;
  $("campaign-start").title = c.available ? "" : "the campaign server (/birs/scan_campaign) is not running";
  $("campaign-cancel").disabled = !running || Boolean(c.cancel_requested);
  const bar = $("campaign-progress");
  const text = $("campaign-progress-text");
  if (running && c.room_index) {
    bar.max = Math.max(1, c.room_count);
    const share = c.coverage !== null && c.coverage_target ? Math.min(1, c.coverage / c.coverage_target) : 0;
    bar.value = c.room_index - 1 + share;
    text.textContent = `coverage ${percent(c.coverage)} of ${percent(c.coverage_target)}, `
      + `${fmt(c.distance_m, 1)} m driven, about ${duration(c.eta_s)} left`;
  } else {
    if (c.state === "finished") bar.value = bar.max;
    else if (!running) bar.value = 0;
    text.textContent = "";
  }
  // a campaign ended: say how, once (not the one that had ended before the page was opened)
  if (campaignView.announced === undefined) campaignView.announced = c.state === "finished" ? c.seq : null;
  if (c.state === "finished" && c.seq !== campaignView.announced) {
    campaignView.announced = c.seq;
    // cancelled: as the supervisor asked; aborted or lost: something stopped it
    showMessage(`scan campaign ${c.outcome}: ${c.message}`, ["succeeded", "cancelled"].includes(c.outcome) ? "info"
      : "error");
  }
  showCampaignResult(c);
  if (campaignView.preview && JSON.stringify([running ? c.room : "", state.storey]) !== campaignView.drawKey) {
    drawCampaign();
  }
}

function wireCampaign() {
  $("campaign-preview").addEventListener("click", guarded(previewCampaign));
  $("campaign-start").addEventListener("click", guarded(startCampaign));
  $("campaign-cancel").addEventListener("click", guarded(cancelCampaign));
}
