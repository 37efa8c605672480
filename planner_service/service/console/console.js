// The Tessera console: chat, the table, the Gantt chart, agents and missions, all from the HTTP API
// (the same endpoints any client uses), the world's SSE stream (the table, live, mission or not)
// and the mission's. Plain JavaScript, no build step, nothing loaded from outside this service.

const SVG = "http://www.w3.org/2000/svg";
const $ = (id) => document.getElementById(id);

const state = {
  token: sessionStorage.getItem("tessera-token") || "",
  layout: null,          // WorldLayout: grid, blocks, stocks, agents
  speed: 1,              // the workers' real-time factor (0: flat out)
  conversation: null,
  missionId: null,
  view: null,            // GET /v1/missions/{id}
  viewAsked: 0,          // how many mission views were asked for, and the number of the one shown:
  viewShown: 0,          // answers may come back out of order, and an older one must not draw over a newer
  events: [],            // the mission's logged events, in order
  // The table as the service's live table has it (GET /v1/world's `table`, then the world's stream):
  // block id -> {id, color, position_m, quaternion_wxyz, moved_by, cell, stock}. It outlives
  // missions, so selecting a mission never resets it.
  table: {},
  tableVersion: null,
  worldStream: null,     // AbortController of the world's stream
  alive: new Map(),      // agent id -> /v1/agents entry
  stream: null,          // AbortController of the open event stream
  refreshTimer: null,
};

// --- HTTP ------------------------------------------------------------------------------------

function headers(extra = {}) {
  const h = { ...extra };
  if (state.token) h.Authorization = `Bearer ${state.token}`;
  return h;
}

async function api(path, options = {}) {
  const response = await fetch(path, { ...options, headers: headers(options.headers) });
  const body = await response.json().catch(() => ({}));
  if (response.status === 401) $("token-box").hidden = false;
  if (!response.ok) {
    const message = (body.error && body.error.message) || `HTTP ${response.status}`;
    throw Object.assign(new Error(message), { status: response.status, body });
  }
  return body;
}

// SSE over fetch rather than EventSource: it can send the API token, and it does not reconnect
// by itself once the mission's stream has ended.
async function streamEvents(path, onEvent, signal) {
  const response = await fetch(path, { headers: headers({ Accept: "text/event-stream" }), signal });
  if (!response.ok || !response.body) throw new Error(`event stream: HTTP ${response.status}`);
  const reader = response.body.pipeThrough(new TextDecoderStream()).getReader();
  let buffer = "";
  let name = "message";
  let data = [];
  for (;;) {
    const { value, done } = await reader.read();
    if (done) return;
    buffer += value;
    const lines = buffer.split(/\r\n|\r|\n/);
    buffer = lines.pop();
    for (const line of lines) {
      if (line === "") {
        if (data.length) onEvent(name, JSON.parse(data.join("\n")));
        name = "message";
        data = [];
      } else if (line.startsWith("event:")) name = line.slice(6).trim();
      else if (line.startsWith("data:")) data.push(line.slice(5).trimStart());
    }
  }
}

// --- small SVG helpers ----------------------------------------------------------------------

function el(tag, attrs = {}, parent = null) {
  const node = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

function text(parent, x, y, content, attrs = {}) {
  const node = el("text", { x, y, ...attrs }, parent);
  node.textContent = content;
  return node;
}

// --- the table --------------------------------------------------------------------------------

const MM = 1000; // the SVG works in millimetres, y pointing down (the front of the table is at the bottom)

function cellCenter(col, row) {
  const g = state.layout;
  return [g.origin_m[0] + (col - (g.cols - 1) / 2) * g.cell_pitch_m,
          g.origin_m[1] + ((g.rows - 1) / 2 - row) * g.cell_pitch_m];
}

function tableBlocks() {
  // A block the table does not list (none should be missing) is drawn where the world starts it.
  const out = {};
  for (const b of state.layout.blocks) {
    const known = state.table[b.id];
    out[b.id] = known ? { xy: known.position_m.slice(0, 2), cell: known.cell, stock: known.stock }
      : { xy: b.position_m, cell: null, stock: null };
  }
  return out;
}

// Labels are laid out for the size the page shows them at: the table's drawing is in millimetres
// and scaled to its panel, so each label's size in millimetres is chosen for LABEL_PX on screen
// (and the Gantt chart is drawn in screen pixels). Nothing is readable only when zoomed.
const LABEL_PX = 12;

function screenScale(svg) {
  // Screen pixels per user unit, as the browser lays the SVG out now.
  const m = svg.getScreenCTM();
  return m && m.a > 0 ? m.a : 1;
}

function overlaps(a, b, gap = 0) {
  return a.x < b.x + b.width + gap && b.x < a.x + a.width + gap && a.y < b.y + b.height + gap && b.y < a.y + a.height + gap;
}

function rowLabels(svg, g, font, obstacles) {
  // The row numbers beside the grid, in the first place where none of them touches a stock tray,
  // an agent or its label: just left of the grid, or centred in the gap between the grid and what
  // stands beside it; the same on the right; or else left of everything.
  const pitch = g.cell_pitch_m * MM;
  const left = cellCenter(0, 0)[0] * MM - pitch / 2, right = cellCenter(g.cols - 1, 0)[0] * MM + pitch / 2;
  const top = -cellCenter(0, 0)[1] * MM - pitch / 2, bottom = top + g.rows * pitch;
  const beside = obstacles.filter((o) => o.y < bottom && o.y + o.height > top);
  const leftGap = Math.max(-Infinity, ...beside.filter((o) => o.x + o.width <= left).map((o) => o.x + o.width));
  const rightGap = Math.min(Infinity, ...beside.filter((o) => o.x >= right).map((o) => o.x));
  const sides = [[left - font * 0.3, "end"], [(leftGap + left) / 2, "middle"], [right + font * 0.3, "start"],
                 [(right + rightGap) / 2, "middle"], [Math.min(...obstacles.map((o) => o.x)) - font * 0.3, "end"]]
    .filter(([x]) => Number.isFinite(x));
  for (const [i, [x, anchor]] of sides.entries()) {
    const nodes = [];
    for (let row = 0; row < g.rows; row++) {
      const [, cy] = cellCenter(0, row);
      nodes.push(text(svg, x, -cy * MM + font * 0.35, row,
                      { class: "axis row-axis", "text-anchor": anchor, "data-testid": "grid-label" }));
    }
    const clear = nodes.every((n) => !obstacles.some((o) => overlaps(n.getBBox(), o, font * 0.12)));
    if (clear || i === sides.length - 1) return;
    nodes.forEach((n) => n.remove());
  }
}

function drawTable(svg, font) {
  // Everything on the table, with labels `font` user units (millimetres) high.
  const g = state.layout;
  const pitch = g.cell_pitch_m * MM;
  const obstacles = [];  // what the row numbers must keep clear of, in user units
  for (const s of g.stocks) {
    const tray = el("rect", { class: "stock", x: (s.center_m[0] - s.size_m[0] / 2) * MM, y: -(s.center_m[1] + s.size_m[1] / 2) * MM,
                              width: s.size_m[0] * MM, height: s.size_m[1] * MM, "data-testid": "stock", "data-stock-id": s.id }, svg);
    const label = text(svg, s.center_m[0] * MM, -(s.center_m[1] - s.size_m[1] / 2) * MM + font * 1.05, s.id,
                       { class: "axis", "text-anchor": "middle", "data-testid": "grid-label" });
    obstacles.push(tray.getBBox(), label.getBBox());
  }
  const targets = new Set((state.view?.target_cells || []).map(([c, r]) => `${c},${r}`));
  const blocks = tableBlocks();
  const onCell = {};  // the cell a block is on, as the planner judges it (upright, flat, near the centre)
  for (const [id, { cell }] of Object.entries(blocks)) {
    if (cell) onCell[`${cell[0]},${cell[1]}`] ??= id;
  }
  for (let row = 0; row < g.rows; row++) {
    for (let col = 0; col < g.cols; col++) {
      const [cx, cy] = cellCenter(col, row);
      const key = `${col},${row}`;
      const rect = el("rect", { class: targets.has(key) ? "cell target" : "cell", x: cx * MM - pitch / 2, y: -cy * MM - pitch / 2,
                                width: pitch, height: pitch, "data-testid": "cell", "data-col": col, "data-row": row,
                                "data-target": String(targets.has(key)), "data-block": onCell[key] || "" }, svg);
      el("title", {}, rect).textContent = `[${col}, ${row}]${onCell[key] ? " " + onCell[key] : ""}`;
    }
  }
  for (let col = 0; col < g.cols; col++) {
    const [cx, cy] = cellCenter(col, 0);
    text(svg, cx * MM, -cy * MM - pitch / 2 - font * 0.3, col,
         { class: "axis", "text-anchor": "middle", "data-testid": "grid-label" });
  }
  const colours = Object.fromEntries(g.blocks.map((b) => [b.id, b.color]));
  const sizes = Object.fromEntries(g.blocks.map((b) => [b.id, b.size_m * MM]));
  for (const [id, { xy: [x, y], cell, stock }] of Object.entries(blocks)) {
    const size = sizes[id] || pitch / 2;
    const block = el("rect", { class: "block", x: x * MM - size / 2, y: -y * MM - size / 2, width: size, height: size,
                               fill: colours[id] || "#888", "data-testid": "block", "data-block-id": id,
                               "data-x-m": x, "data-y-m": y, "data-cell": cell ? cell.join(",") : "",
                               "data-stock": stock || "" }, svg);
    el("title", {}, block).textContent = `${id}${cell ? ` on [${cell.join(", ")}]` : stock ? ` in ${stock}` : ""}`;
  }
  for (const a of g.agents) {
    const up = state.alive.has(a.id);
    const dot = el("circle", { class: up ? "agent" : "agent down", cx: a.base_m[0] * MM, cy: -a.base_m[1] * MM, r: pitch * 0.35 }, svg);
    const label = text(svg, a.base_m[0] * MM + pitch * 0.45, -a.base_m[1] * MM + font * 0.35,
                       `${a.id} (${a.kind === "human" ? "person" : "arm"})`, { class: "agent-label", "data-testid": "grid-label" });
    obstacles.push(dot.getBBox(), label.getBBox());
  }
  rowLabels(svg, g, font, obstacles);
  return { targets, onCell };
}

function drawGrid() {
  const svg = $("grid");
  svg.replaceChildren();
  const g = state.layout;
  if (!g) return;
  // First fit the drawing without its labels, then size the labels for the scale that gives, fit
  // the drawing with them, and again until the scale holds (the labels' room changes it a little).
  const pitch = g.cell_pitch_m * MM;
  const points = [];
  for (const s of g.stocks) {
    points.push([s.center_m[0] - s.size_m[0] / 2, s.center_m[1] - s.size_m[1] / 2],
                [s.center_m[0] + s.size_m[0] / 2, s.center_m[1] + s.size_m[1] / 2]);
  }
  for (const a of g.agents) points.push(a.base_m);
  points.push(cellCenter(0, 0), cellCenter(g.cols - 1, g.rows - 1));
  const xs = points.map((p) => p[0] * MM);
  const ys = points.map((p) => -p[1] * MM);
  const pad = pitch * 1.2;
  const x0 = Math.min(...xs) - pad, y0 = Math.min(...ys) - pad;
  svg.setAttribute("viewBox", `${x0} ${y0} ${Math.max(...xs) - x0 + pad} ${Math.max(...ys) - y0 + pad}`);
  let drawn = null;
  for (let pass = 0; pass < 4; pass++) {
    const scale = screenScale(svg);
    const font = LABEL_PX / scale;
    svg.replaceChildren();
    svg.style.fontSize = `${font}px`;
    drawn = drawTable(svg, font);
    const box = svg.getBBox();
    const margin = font * 0.4;
    svg.setAttribute("viewBox", `${box.x - margin} ${box.y - margin} ${box.width + 2 * margin} ${box.height + 2 * margin}`);
    if (Math.abs(screenScale(svg) - scale) < scale * 0.01) break;
  }
  svg.dataset.tableVersion = state.tableVersion ?? "";
  const { targets, onCell } = drawn;
  const filled = [...targets].filter((k) => onCell[k]).length;
  $("grid-count").textContent = targets.size ? `${filled}/${targets.size} target cells hold a block` : "";
}

// --- the plan in force ----------------------------------------------------------------------------
// The mission view has `schedule` (the plan as first made), `tasks` (the plan in force: the last
// repair's tasks, or the first plan's, each with its kind, status and attempt) and `replans` (one per
// repair); the stream's `plan_update` events bring the same as they happen (PlanUpdate: `revision`,
// `replan`, `tasks`). Whichever of the two has seen more repairs is the newer.

const RETRIED = /^(.*)\.(\d+)$/;

function attemptOf(wireId) {
  // A task goes out as `place_1_0`, then `place_1_0.2`, `.3`... when it is redone.
  const m = RETRIED.exec(wireId);
  return m ? { task_id: m[1], attempt: Number(m[2]) } : { task_id: wireId, attempt: 1 };
}

function planUpdates() {
  return state.events.filter((e) => e.kind === "plan_update" && Array.isArray(e.tasks));
}

function listedRepairs() {
  return Array.isArray(state.view?.replans) ? state.view.replans : [];
}

function repairs() {
  const streamed = planUpdates().map((u) => u.replan).filter(Boolean);
  const listed = listedRepairs();
  return streamed.length > listed.length ? streamed : listed;
}

function planned(t) {
  return { task_id: t.task_id, kind: t.kind || "place", agent_id: t.agent_id, block_id: t.block_id, cell: t.cell,
           start: t.planned_start_s, end: t.planned_end_s, status: t.status || "waiting", attempt: t.attempt || 1 };
}

function firstPlan() {
  return (state.view?.schedule?.assignments || []).map((a) => planned(
    { ...a, kind: "place", planned_start_s: a.start_s, planned_end_s: a.end_s }));
}

function planInForce() {
  const updates = planUpdates();
  if (updates.length && updates.length > listedRepairs().length) return updates[updates.length - 1].tasks.map(planned);
  if (Array.isArray(state.view?.tasks)) return state.view.tasks.map(planned);
  return firstPlan();
}

function withdrawnByRepair(tasks) {
  // Tasks a repair cancelled (no longer needed, or gone to someone else under a new plan): not part
  // of the plan any more. Those cancelled because the mission stopped stay what they were planned as.
  const updates = planUpdates();
  const last = updates[updates.length - 1];
  const saidByRepair = new Set((last?.tasks || []).filter((t) => t.status === "cancelled").map((t) => t.task_id));
  const running = state.view && !["done", "failed", "cancelled"].includes(state.view.status);
  return new Set(tasks.filter((t) => t.status === "cancelled" && (running || saidByRepair.has(t.task_id)))
    .map((t) => t.task_id));
}

function supersededBars(first, current, withdrawn) {
  // The first plan's bars that the plan in force moved (other agent, other times) or withdrew, and
  // tasks a repair added and a later one withdrew: drawn dashed, where they were.
  const now = new Map(current.map((t) => [t.task_id, t]));
  const moved = first.filter((o) => {
    const t = now.get(o.task_id);
    return !t || withdrawn.has(t.task_id) || t.agent_id !== o.agent_id ||
      Math.abs(t.start - o.start) > 0.01 || Math.abs(t.end - o.end) > 0.01;
  });
  const known = new Set(first.map((o) => o.task_id));
  return moved.concat(current.filter((t) => withdrawn.has(t.task_id) && !known.has(t.task_id)));
}

function taskLabel(t) {
  if (!t) return "";
  const cell = t.cell ? `[${t.cell[0]},${t.cell[1]}]` : "";
  return t.kind === "clear" ? `clear ${cell || t.block_id}` : cell || t.task_id;
}

function describeRepair(r, i) {
  const at = Number(r.at_s);
  const seconds = (s) => (Number.isFinite(Number(s)) ? Number(s).toFixed(1) : "?");
  return `re-plan ${i + 1}${Number.isFinite(at) ? ` at ${at.toFixed(1)} s` : ""}: ${r.reason} → ${r.decision} · ` +
         `makespan ${seconds(r.makespan_before_s)} → ${seconds(r.makespan_after_s)} s`;
}

// --- the Gantt chart ------------------------------------------------------------------------------

function actualBars() {
  // One bar per attempt, from the task events (they carry the id the task went out under, e.g.
  // `place_1_0.2`). Times on the plan's axis: the agents' wall clock since the first event, times
  // the workers' speed (at 'max' there is no such factor: plain wall seconds, and the chart says so).
  const walls = state.events.filter((e) => e.kind === "task" && e.wall_time_s).map((e) => e.wall_time_s);
  if (!walls.length) return [];
  const t0 = Math.min(...walls);
  const factor = state.speed > 0 ? state.speed : 1;
  const latest = (Math.max(...walls) - t0) * factor;
  const runs = new Map();
  for (const e of state.events) {
    if (e.kind !== "task") continue;
    const key = `${e.task_id} ${e.agent_id}`;
    if (!runs.has(key)) runs.set(key, { wire_id: e.task_id, ...attemptOf(e.task_id), agent_id: e.agent_id });
    const run = runs.get(key);
    const at = (e.wall_time_s - t0) * factor;
    if (e.event === "started") run.start = at;
    if (e.event === "done" || e.event === "failed") { run.end = at; run.result = e.event; run.reason = e.reason; }
  }
  return [...runs.values()].filter((r) => r.start !== undefined)
    .map((r) => ({ ...r, end: r.end ?? latest, result: r.result || "running" }));
}

function ganttBar(svg, x, t, kind, y, h, cls, title) {
  const node = el("rect", { class: cls, x: x(t.start), y, width: Math.max(1.5, x(t.end) - x(t.start)), height: h,
                            "data-testid": "gantt-bar", "data-task-id": t.id, "data-agent-id": t.agent_id,
                            "data-kind": kind, "data-task-kind": t.kind || "place", "data-attempt": t.attempt }, svg);
  el("title", {}, node).textContent = `${title} ${kind} ${t.start.toFixed(1)}–${t.end.toFixed(1)} s`;
  return node;
}

function textWidth(svg, content, cls) {
  // The width a label takes on screen (the Gantt chart is drawn in screen pixels).
  const probe = text(svg, 0, 0, content, { class: cls });
  const width = probe.getComputedTextLength();
  probe.remove();
  return width;
}

function drawAgentRow(svg, x, y, rowH, agent, { current, superseded, actual, byTask }) {
  const half = rowH / 2 - 4;
  for (const t of superseded.filter((s) => s.agent_id === agent)) {
    const node = el("rect", { class: `bar-planned superseded${t.kind === "clear" ? " clear" : ""}`, x: x(t.start), y: y + 2,
                              width: Math.max(1.5, x(t.end) - x(t.start)), height: half, "data-task-id": t.task_id }, svg);
    el("title", {}, node).textContent =
      `${t.task_id} ${taskLabel(t)}: superseded by a re-plan (was ${t.start.toFixed(1)}–${t.end.toFixed(1)} s)`;
  }
  for (const t of current.filter((s) => s.agent_id === agent)) {
    const node = ganttBar(svg, x, { ...t, id: t.task_id }, "planned", y + 2, half,
                          `bar-planned${t.kind === "clear" ? " clear" : ""}`,
                          `${t.task_id} ${taskLabel(t)}${t.attempt > 1 ? ` (attempt ${t.attempt})` : ""} ${t.status}`);
    node.dataset.status = t.status;
    // A label only where it fits inside its bar: bars of one agent never overlap, so neither do labels.
    const room = x(t.end) - x(t.start) - 4;
    const label = taskLabel(t);
    const shown = [label, t.kind === "clear" ? "clear" : null].find((w) => w && textWidth(svg, w, "bar-label") <= room);
    if (shown) {
      text(svg, (x(t.start) + x(t.end)) / 2, y + 2 + half / 2, shown,
           { class: "bar-label", "text-anchor": "middle", "dominant-baseline": "central", "data-testid": "gantt-label" });
    }
  }
  for (const r of actual.filter((s) => s.agent_id === agent)) {
    const task = byTask.get(r.task_id);
    const node = ganttBar(svg, x, { ...r, id: r.wire_id, kind: task?.kind }, "actual", y + rowH / 2, half,
                          `bar-actual ${r.result === "done" ? "" : r.result}${task?.kind === "clear" ? " clear" : ""}`,
                          `${r.wire_id} ${taskLabel(task)} ${r.result}${r.reason ? ` (${r.reason})` : ""}`);
    node.dataset.result = r.result;
  }
}

const MARKER_LANES = 3;   // rows of re-plan labels above the chart before the labels get shorter
const LANE_PX = 16;

function markerLayout(svg, marks, right) {
  // Each re-plan's label in the first row (lane) where it overlaps no other: right of its marker,
  // or left of it near the chart's right edge. When more than MARKER_LANES rows would be needed,
  // the labels get shorter ("re-plan 2: late", then "2"); the whole story is in each marker's
  // title and in the missions panel.
  const forms = [(m) => `re-plan ${m.n}: ${m.r.reason}, ${m.r.decision}`, (m) => `re-plan ${m.n}: ${m.r.reason}`,
                 (m) => `${m.n}`];
  let placed = [];
  for (const [f, form] of forms.entries()) {
    const lanes = [];
    placed = marks.map((m) => {
      const words = form(m);
      const w = textWidth(svg, words, "replan-label");
      const end = m.px + 3 + w <= right;
      const span = end ? [m.px + 3, m.px + 3 + w] : [m.px - 3 - w, m.px - 3];
      let lane = lanes.findIndex((taken) => taken.every(([a, b]) => span[1] + 4 <= a || b + 4 <= span[0]));
      if (lane < 0) lane = lanes.push([]) - 1;
      lanes[lane].push(span);
      return { ...m, words, lane, x: end ? span[0] : span[1], anchor: end ? "start" : "end" };
    });
    if (lanes.length <= MARKER_LANES || f === forms.length - 1) return { placed, lanes: lanes.length };
  }
  return { placed, lanes: 0 };
}

function drawRepairMarkers(svg, placed, lanes, top, bottom) {
  // The first lane is the highest: a later marker's line, starting in a lower lane, stays clear of
  // the labels above it; and every line is drawn before any label, whose halo covers what crosses it.
  const baseline = (m) => top - 8 - (lanes - 1 - m.lane) * LANE_PX;
  const story = (m) => `${describeRepair(m.r, m.n - 1)}${m.r.detail ? "\n" + m.r.detail : ""}`;
  for (const m of placed) {
    const g = el("g", { class: "replan", "data-testid": "gantt-replan", "data-revision": m.n, "data-reason": m.r.reason,
                        "data-decision": m.r.decision, "data-at-s": m.at }, svg);
    el("line", { class: "replan-line", x1: m.px, x2: m.px, y1: baseline(m) - 11, y2: bottom }, g);
    el("title", {}, g).textContent = story(m);
  }
  for (const m of placed) {
    const g = el("g", {}, svg);
    el("title", {}, g).textContent = story(m);
    text(g, m.x, baseline(m), m.words, { class: "replan-label", "text-anchor": m.anchor, "data-testid": "gantt-label",
                                         "data-revision": m.n });
  }
}

function drawGantt() {
  const svg = $("gantt");
  svg.replaceChildren();
  const width = Math.max(320, Math.floor(svg.getBoundingClientRect().width));  // 1 user unit = 1 screen pixel
  if (!state.view?.schedule) {
    svg.setAttribute("viewBox", `0 0 ${width} 40`);
    text(svg, 10, 24, "no plan yet", { class: "tick" });
    return;
  }
  const first = firstPlan();
  const inForce = planInForce();
  const withdrawn = withdrawnByRepair(inForce);
  const current = inForce.filter((t) => !withdrawn.has(t.task_id));
  const superseded = supersededBars(first, inForce, withdrawn);
  const actual = actualBars();
  const byTask = new Map(first.concat(inForce).map((t) => [t.task_id, t]));
  const agents = [...new Set([...(state.layout?.agents || []).map((a) => a.id),
                              ...inForce.map((t) => t.agent_id), ...actual.map((r) => r.agent_id)])];
  const span = Math.max(1, state.view.schedule.makespan_s || 0, ...inForce.map((t) => t.end), ...actual.map((r) => r.end),
                        ...repairs().map((r) => Number(r.at_s) || 0));
  // In screen pixels: room on the left for the agents' names, on the right for half the last tick's label.
  const ticks = [0, 1, 2, 3, 4].map((i) => (span * i) / 4);
  const tickText = (t) => `${t.toFixed(1)} s`;
  const left = Math.ceil(Math.max(24, ...agents.map((a) => textWidth(svg, a, "row-label"))) + 12);
  const right = width - Math.ceil(textWidth(svg, tickText(span), "tick") / 2 + 4);
  const x = (t) => left + (t / span) * (right - left);
  const marks = repairs().map((r, i) => ({ r, n: i + 1, at: Number(r.at_s) }))
    .filter((m) => Number.isFinite(m.at)).map((m) => ({ ...m, px: x(Math.min(m.at, span)) }));
  const { placed, lanes } = markerLayout(svg, marks, width);
  const rowH = 44, top = 10 + lanes * LANE_PX;
  const bottom = top + agents.length * rowH;
  svg.setAttribute("viewBox", `0 0 ${width} ${bottom + 24}`);
  for (const t of ticks) {
    el("line", { class: "gridline", x1: x(t), x2: x(t), y1: top - 4, y2: bottom }, svg);
    text(svg, x(t), bottom + 16, tickText(t), { class: "tick", "text-anchor": "middle", "data-testid": "gantt-label" });
  }
  agents.forEach((agent, i) => {
    const y = top + i * rowH;
    text(svg, left - 8, y + rowH / 2, agent,
         { class: "row-label", "text-anchor": "end", "dominant-baseline": "central", "data-testid": "gantt-label" });
    drawAgentRow(svg, x, y, rowH, agent, { current, superseded, actual, byTask });
  });
  drawRepairMarkers(svg, placed, lanes, top, bottom);
  $("gantt-clock").textContent = actual.length && state.speed <= 0
    ? "(planned in plan seconds; actual and re-plans in wall seconds: the workers run flat out)" : "(plan seconds)";
}

// --- agents ---------------------------------------------------------------------------------------

function currentTasks() {
  const running = {};
  for (const e of state.events) {
    if (e.kind !== "task") continue;
    if (e.event === "started") running[e.agent_id] = e.task_id;
    else if ((e.event === "done" || e.event === "failed") && running[e.agent_id] === e.task_id) delete running[e.agent_id];
  }
  return running;
}

function describeRunning(wireId) {
  const { task_id, attempt } = attemptOf(wireId);
  const task = planInForce().find((t) => t.task_id === task_id) || firstPlan().find((t) => t.task_id === task_id);
  const cell = task?.cell ? `[${task.cell.join(", ")}]` : "";
  const what = !task ? wireId : task.kind === "clear" ? `clearing ${task.block_id}${cell ? " from " + cell : ""}`
    : `placing ${cell || task_id}`;
  return attempt > 1 ? `${what} (attempt ${attempt})` : what;
}

function drawAgents() {
  const list = $("agents");
  list.replaceChildren();
  const running = currentTasks();
  const safety = safetyModes();
  const known = new Map((state.layout?.agents || []).map((a) => [a.id, a]));
  const ids = [...new Set([...known.keys(), ...state.alive.keys()])];
  for (const id of ids) {
    const live = state.alive.get(id);
    const kind = known.get(id)?.kind || live?.profile?.kind || "unknown";
    const li = document.createElement("li");
    li.dataset.testid = "agent";
    li.dataset.agentId = id;
    li.dataset.alive = String(Boolean(live));
    const task = running[id] ? describeRunning(running[id]) : "idle";
    // While the mission runs: after it, the arm's last command says nothing of what it does now.
    const mode = kind === "manipulator" && state.view?.status === "executing" ? safety[id] : undefined;
    if (mode) li.dataset.safety = mode.mode;
    const stranger = live && !known.has(id) ? " · not in this world" : "";
    li.innerHTML = `<span class="dot"></span><b></b><span class="muted"></span>`;
    li.querySelector("b").textContent = id;
    li.querySelector(".muted").textContent =
      `${kind === "human" ? "person" : kind === "manipulator" ? "arm" : kind} · ${live ? "connected" : "not connected"}` +
      `${live ? " · " + task : ""}${stranger}`;
    if (mode && mode.mode !== "full") {
      const badge = document.createElement("span");
      badge.className = "safety";
      badge.dataset.testid = "safety-mode";
      badge.textContent = describeMode(mode);
      li.appendChild(badge);
    }
    list.appendChild(li);
  }
}

async function refreshAgents() {
  try {
    const body = await api("/v1/agents");
    state.alive = new Map(body.agents.map((a) => [a.id, a]));
    for (const id of body.unknown || []) state.alive.set(id, { id, profile: null }); // shown, marked, never planned with
    $("service-state").textContent = `connected · ${body.agents.length} agent(s) live`;
  } catch (err) {
    $("service-state").textContent = `service: ${err.message}`;
  }
  drawAgents();
  drawGrid();
}

// --- missions ----------------------------------------------------------------------------------------

function drawRepairs() {
  const list = $("replans");
  list.replaceChildren();
  const all = repairs();
  $("replans-head").hidden = !all.length;
  all.forEach((r, i) => {
    const li = document.createElement("li");
    li.dataset.testid = "replan";
    li.dataset.reason = r.reason;
    li.dataset.decision = r.decision;
    li.innerHTML = "<span></span><span class=\"muted\"></span>";
    li.firstChild.textContent = describeRepair(r, i);
    li.lastChild.textContent = [r.detail, r.tasks_changed ? `${r.tasks_changed} task(s) changed` : ""].filter(Boolean).join("; ");
    list.appendChild(li);
  });
}

function drawMission() {
  const v = state.view;
  const status = $("mission-status");
  if (!v) { status.textContent = "no mission selected"; return; }
  status.textContent = `${v.id}: ${v.status}`;
  status.dataset.status = v.status;
  $("mission-message").textContent =
    `${v.mission} · ${v.progress.done}/${v.progress.total} tasks done${v.message ? " · " + v.message : ""}`;
  $("execute").disabled = v.status !== "planned";
  $("cancel").disabled = !["planned", "queued", "executing"].includes(v.status);
  drawRepairs();
  for (const li of $("mission-list").children) li.classList.toggle("selected", li.dataset.id === v.id);
}

function describeUpdate(u) {
  const r = u.replan || {};
  const makespan = (s) => Number(s).toFixed(1);
  return `re-plan ${u.revision}: ${r.reason} → ${r.decision}, ${r.tasks_changed ?? "?"} task(s) changed, ` +
         `makespan ${makespan(r.makespan_before_s)} → ${makespan(r.makespan_after_s)} s${r.detail ? " (" + r.detail + ")" : ""}`;
}

// --- run-time safety (docs/safety.md): the monitor's commands to the arms, and its figures at the end ---

function describeMode(c) {
  const mode = c.mode === "stop" ? "PROTECTIVE STOP" : c.mode === "reduced" ? `slowed to ${Math.round(c.speed_scale * 100)}%` : "full speed";
  const near = c.separation_m != null
    // The protective distance is the one for the arm's speed at that moment (a slowed or stopped arm needs less).
    ? ` (${c.person} ${c.separation_m.toFixed(2)} m away; protective distance at its speed then ` +
      `${(c.protective_distance_m ?? 0).toFixed(2)} m)` : "";
  return mode + near;
}

function describeSafety(s) {
  const figures = [`${s.stops} protective stop(s)`, `slowed ${s.reduced_speed_s.toFixed(1)} s`, `stopped ${s.stopped_s.toFixed(1)} s`];
  if (s.min_separation_m != null) {
    figures.push(`least separation ${s.min_separation_m.toFixed(3)} m (${s.min_separation_arm}, ${s.min_separation_person}; ` +
                 `protective distance at its speed then ${(s.protective_distance_m ?? 0).toFixed(3)} m)`);
  }
  const head = s.violations_s > 0
    ? `SAFETY VIOLATION: an arm moved ${s.violations_s.toFixed(2)} s closer to a person than its speed allowed`
    : "safety: no violation";
  return `${head} · ${figures.join(" · ")}`;
}

function safetyModes() {
  // Each arm's last commanded mode in this mission (the monitor's `safety` events).
  const modes = {};
  for (const e of state.events) if (e.kind === "safety") modes[e.arm_id] = e;
  return modes;
}

function logEvent(name, data) {
  const li = document.createElement("li");
  const what = name === "task" ? `${data.agent_id} ${data.event} ${data.task_id}${data.reason ? " (" + data.reason + ")" : ""}`
    : name === "status" ? `mission ${data.status}${data.message ? ": " + data.message : ""}`
    : name === "plan_update" ? describeUpdate(data)
    : name === "rule_violation" ? `RULE BROKEN: ${data.message}`
    : name === "safety" ? `${data.arm_id} ${describeMode(data)}`
    : name === "safety_summary" ? describeSafety(data)
    : name === "step_back" ? `ASKED: ${data.detail}`
    : `${name} ${JSON.stringify(data).slice(0, 160)}`;
  li.textContent = what;
  li.dataset.kind = name;
  if (name === "safety") li.dataset.mode = data.mode;
  if (name === "safety_summary") li.dataset.violation = String(data.violations_s > 0);
  const log = $("event-log");
  log.appendChild(li);
  log.scrollTop = log.scrollHeight;
}

function redraw() {
  drawMission();
  drawGrid();
  drawGantt();
  drawAgents();
}

function scheduleRefresh() {
  // Many events arrive together: read the mission view once after them, not once each.
  clearTimeout(state.refreshTimer);
  state.refreshTimer = setTimeout(refreshMission, 250);
}

async function refreshMission() {
  if (!state.missionId) return;
  const asked = ++state.viewAsked;
  const id = state.missionId;
  try {
    const view = await api(`/v1/missions/${id}`);
    // A stream event's refresh and an action's can cross: a cancel's "cancelled" must not be drawn
    // over by a "planned" asked for before it, nor another mission's view by the one selected before.
    if (asked < state.viewShown || id !== state.missionId) return;
    state.viewShown = asked;
    state.view = view;
  } catch (err) {
    $("mission-message").textContent = err.message;
  }
  redraw();
  refreshMissionList();
}

function onStreamEvent(name, data) {
  if (name === "pose") return; // the world's stream has every pose already, mission or not
  if (name !== "status") state.events.push(data);
  logEvent(name, data);
  if (name === "status" || name === "plan_update") refreshMission();
  else scheduleRefresh();
  if (state.view) drawMission();
  drawGantt();
  drawAgents();
}

async function selectMission(id) {
  if (state.stream) state.stream.abort();
  state.missionId = id;
  state.events = [];
  $("event-log").replaceChildren();
  await refreshMission();
  const controller = new AbortController();
  state.stream = controller;
  streamEvents(`/v1/missions/${id}/events`, onStreamEvent, controller.signal).catch((err) => {
    if (err.name !== "AbortError") logEvent("stream", { error: err.message });
  });
}

async function refreshMissionList() {
  try {
    const body = await api("/v1/missions?limit=20");
    const list = $("mission-list");
    list.replaceChildren();
    for (const m of body.missions) { // newest first
      const li = document.createElement("li");
      li.dataset.id = m.id;
      li.innerHTML = "<span></span><span class=\"muted\"></span>";
      li.firstChild.textContent = `${m.id} ${m.mission}`;
      li.lastChild.textContent = m.status;
      li.classList.toggle("selected", m.id === state.missionId);
      li.addEventListener("click", () => selectMission(m.id));
      list.appendChild(li);
    }
  } catch (err) {
    /* the list is a convenience; the selected mission still shows */
  }
}

async function missionAction(action) {
  if (!state.missionId) return;
  try {
    await api(`/v1/missions/${state.missionId}/${action}`, { method: "POST" });
  } catch (err) {
    $("mission-message").textContent = err.message;
  }
  refreshMission();
}

// --- the table, live ----------------------------------------------------------------------------------
// The world's stream sends the whole table on connect, then each block that moves: a reconnect
// (the service restarted, say) starts from the table again, so nothing is missed.

function setTable(table) {
  state.table = Object.fromEntries(table.blocks.map((b) => [b.id, b]));
  state.tableVersion = table.version;
}

function onWorldEvent(name, data) {
  if (name === "table") setTable(data);
  else if (name === "pose") {
    state.table[data.block.id] = data.block;
    state.tableVersion = data.version;
  } else return;
  drawGrid();
}

async function followTable() {
  for (let wait = 1000; ; wait = Math.min(wait * 2, 10000)) {
    const controller = new AbortController();
    state.worldStream = controller;
    try {
      await streamEvents("/v1/world/events", (name, data) => { wait = 1000; onWorldEvent(name, data); }, controller.signal);
    } catch (err) {
      if (err.name === "AbortError") return;
    }
    await new Promise((resolve) => setTimeout(resolve, wait));
  }
}

// --- chat ------------------------------------------------------------------------------------------

function say(role, content, error = false) {
  const div = document.createElement("div");
  div.className = `chat-message ${role}${error ? " error" : ""}`;
  div.dataset.testid = "chat-message";
  div.dataset.role = role;
  div.textContent = content;
  const log = $("chat-log");
  log.appendChild(div);
  log.scrollTop = log.scrollHeight;
}

async function send(event) {
  event.preventDefault();
  const input = $("chat-input");
  const message = input.value.trim();
  if (!message) return;
  input.value = "";
  say("user", message);
  $("chat-send").disabled = true;
  try {
    const body = { message };
    if (state.conversation) body.conversation_id = state.conversation;
    const reply = await api("/v1/chat", { method: "POST", headers: { "Content-Type": "application/json" },
                                          body: JSON.stringify(body) });
    state.conversation = reply.conversation_id;
    say("assistant", reply.reply, Boolean(reply.error));
    if (reply.mission_id && reply.mission_id !== state.missionId) await selectMission(reply.mission_id);
    else if (reply.mission_id) await refreshMission();
  } catch (err) {
    say("assistant", err.message, true);
  } finally {
    $("chat-send").disabled = false;
    input.focus();
  }
}

function redrawOnResize() {
  // Labels are sized for the width the drawings have on screen: a panel that changes width is
  // drawn again, on the next frame (not inside the observer's own delivery).
  const widths = new Map();
  const draw = { "table-panel": drawGrid, "gantt-panel": drawGantt };
  const observer = new ResizeObserver((entries) => {
    for (const entry of entries) {
      const w = Math.round(entry.contentRect.width);
      if (widths.get(entry.target.id) === w) continue;
      const first = !widths.has(entry.target.id);
      widths.set(entry.target.id, w);
      if (!first) requestAnimationFrame(draw[entry.target.id]);
    }
  });
  Object.keys(draw).forEach((id) => observer.observe($(id)));
}

// --- start ---------------------------------------------------------------------------------------

async function start() {
  $("chat-form").addEventListener("submit", send);
  $("chat-input").addEventListener("keydown", (e) => {
    if (e.key === "Enter" && !e.shiftKey) send(e);
  });
  $("execute").addEventListener("click", () => missionAction("execute"));
  $("cancel").addEventListener("click", () => missionAction("cancel"));
  $("token").addEventListener("change", (e) => {
    state.token = e.target.value;
    sessionStorage.setItem("tessera-token", state.token);
    location.reload();
  });
  try {
    const world = await api("/v1/world");
    state.layout = world.layout;
    state.speed = world.worker_speed;
    setTable(world.table);
  } catch (err) {
    $("service-state").textContent = `service: ${err.message}`;
    return;
  }
  followTable();
  await refreshAgents();
  await refreshMissionList();
  drawGantt();
  setInterval(refreshAgents, 2000);
  redrawOnResize();
  document.body.dataset.ready = "true";
}

start();
