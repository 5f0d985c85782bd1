// robodolphin web ground station — the page's one script (no build step, no library).
//
// It opens the WebSocket /ws and draws what the server sends (docs/web.md): `hello`,
// `status`, `mission`, `history`, `state` and `reply` messages. Live, its buttons send
// `command` messages; in a replay, the slider and buttons send `replay` messages. The
// server computes the body's points from the vehicle's reported geometry; this script only
// draws them. Maps are seen from above with north to the right and east down the page
// (as `dolphin-gcs plot` draws them: right-handed, a turn to starboard looks like one).
"use strict";

const HISTORY_WINDOW_S = 60;  // the strip charts show the last minute
const CLOSEUP_M = 1.8;        // width of the close-up view [m]
const HISTORY_KEPT = 36000;   // samples the page keeps (30 min at 20 Hz), oldest dropped

const page = {
  hello: null, state: null, mission: null, pool: { x_m: [0, 15], y_m: [0, 2] },
  history: { t_s: [], x_m: [], y_m: [], xte_m: [], speed_mps: [], beta_deg: [], heading_deg: [] },
  frames: 0, nextId: 1, ws: null, sliding: false,
};
window.dolphinPage = page;  // for people and tests looking at the page from the console

const $ = (id) => document.getElementById(id);
const fmt = (v, digits, unit) => (v === null || v === undefined) ? "—" : v.toFixed(digits) + (unit || "");

// -- the connection -------------------------------------------------------------------------
function connect() {
  const ws = new WebSocket(`ws://${location.host}/ws`);
  page.ws = ws;
  ws.onmessage = (event) => receive(JSON.parse(event.data));
  ws.onclose = () => {
    setBadge("source", "disconnected", "bad");
    window.setTimeout(connect, 1000);
  };
}

function send(message) {
  if (page.ws && page.ws.readyState === WebSocket.OPEN) {
    page.ws.send(JSON.stringify(message));
    return true;
  }
  return false;
}

function receive(m) {
  switch (m.type) {
    case "hello": onHello(m); break;
    case "status": $("status").textContent = m.text; break;
    case "mission": page.mission = m; if (m.pool) page.pool = m.pool; break;
    case "history": page.history = m; break;
    case "state": onState(m); break;
    case "reply": onReply(m); break;
    default: break;
  }
}

function onHello(m) {
  page.hello = m;
  const replay = m.source === "replay";
  setBadge("source", replay ? `replay ${m.replay.file}` : `live ${m.connect}`, replay ? "warn" : "ok");
  $("controls").hidden = replay;
  $("replay").hidden = !replay;
  if (replay) {
    const speed = $("speed");
    speed.innerHTML = "";
    for (const s of m.replay.speeds) {
      const option = document.createElement("option");
      option.value = String(s);
      option.textContent = `×${s}`;
      option.selected = s === 1;
      speed.appendChild(option);
    }
    if (m.replay.notes.length) $("status").textContent = m.replay.notes.join("; ");
  }
}

// -- state ----------------------------------------------------------------------------------
function onState(s) {
  page.state = s;
  const h = page.history;
  if (s.x_m !== null && s.t_s !== null && (h.t_s.length === 0 || s.t_s > h.t_s[h.t_s.length - 1])) {
    for (const name of Object.keys(h)) {
      if (!Array.isArray(h[name])) continue;
      h[name].push(s[name]);
      if (h[name].length > HISTORY_KEPT) h[name].splice(0, h[name].length - HISTORY_KEPT);
    }
  }
  showNumbers(s);
  draw();
  if (s.replay) showReplay(s.replay);
}

function setBadge(id, text, kind) {
  const el = $(id);
  el.textContent = text;
  el.className = "badge" + (kind ? " " + kind : "");
}

function showNumbers(s) {
  setBadge("mode", `mode ${s.mode || "—"}`, s.mode === "FAILSAFE" ? "bad" : s.mode === "AUTO" ? "ok" : "");
  setBadge("armed", s.armed === null ? "—" : (s.armed ? "ARMED" : "disarmed"), s.armed ? "warn" : "");
  setBadge("link", s.link_ok ? `link ok, ${s.link.loss_pct} % lost` : "LINK LOST", s.link_ok ? "ok" : "bad");
  const fs = $("failsafes");
  fs.innerHTML = "";
  for (const f of s.failsafes) {
    const b = document.createElement("span");
    b.className = "badge bad";
    b.textContent = f;
    fs.appendChild(b);
  }
  $("v-pos").textContent = s.x_m === null ? "—" : `${s.x_m.toFixed(2)} m, ${s.y_m.toFixed(2)} m`;
  $("v-heading").textContent = `${fmt(s.heading_deg, 1, "°")} / ${fmt(s.course_deg === null ? null : (s.course_deg + 360) % 360, 1, "°")}`;
  $("v-xte").textContent = fmt(s.xte_m, 3, " m");
  $("v-speed").textContent = fmt(s.speed_mps, 3, " m/s");
  $("v-beta").textContent = fmt(s.beta_deg, 1, "°");
  const count = s.mission_count;
  $("v-mission").textContent = count ? `item ${s.mission_current} of ${count} ${s.mission_state || ""}` : "no mission";
  $("mission-bar").max = Math.max(1, count || 1);
  $("mission-bar").value = count ? Math.min(s.mission_current || 0, count) : 0;
  $("v-joints").textContent = s.joint_deg ? s.joint_deg.map((a) => a.toFixed(0)).join(" ") : "—";
  $("v-loop").textContent = `${fmt(s.loop.p99_us, 0, " µs")} / ${fmt(s.loop.overruns, 0)}`;
  $("v-geometry").textContent = s.geometry_source === "vehicle" ? "reported by the vehicle" : "defaults (not reported)";
  const list = $("messages");
  list.innerHTML = "";
  for (const msg of s.messages.slice().reverse()) {
    const li = document.createElement("li");
    li.textContent = `${msg.level}: ${msg.text}`;
    li.className = msg.severity <= 3 ? "bad" : msg.severity <= 4 ? "warn" : "";
    list.appendChild(li);
  }
}

// -- drawing --------------------------------------------------------------------------------
// A view maps NED (north, east) [m] to canvas pixels: x = x0 + (n − n0)·k, y = y0 + (e − e0)·k.
function view(canvas, n0, n1, e0, e1, margin) {
  const k = Math.min((canvas.width - 2 * margin) / (n1 - n0), (canvas.height - 2 * margin) / (e1 - e0));
  const x0 = (canvas.width - (n1 - n0) * k) / 2;
  const y0 = (canvas.height - (e1 - e0) * k) / 2;
  return { k, px: (n) => x0 + (n - n0) * k, py: (e) => y0 + (e - e0) * k };
}

function polyline(ctx, v, points) {
  ctx.beginPath();
  points.forEach(([n, e], i) => (i ? ctx.lineTo(v.px(n), v.py(e)) : ctx.moveTo(v.px(n), v.py(e))));
  ctx.stroke();
}

function drawScene(ctx, v, s, detailed) {
  const p = page.pool;
  ctx.fillStyle = getComputedStyle(document.documentElement).getPropertyValue("--water") || "#e8f3fa";
  ctx.fillRect(v.px(p.x_m[0]), v.py(p.y_m[0]), (p.x_m[1] - p.x_m[0]) * v.k, (p.y_m[1] - p.y_m[0]) * v.k);
  ctx.strokeStyle = "#345"; ctx.lineWidth = 2;
  ctx.strokeRect(v.px(p.x_m[0]), v.py(p.y_m[0]), (p.x_m[1] - p.x_m[0]) * v.k, (p.y_m[1] - p.y_m[0]) * v.k);
  if (page.mission && page.mission.items.length) {
    const pts = page.mission.items.map((w) => [w.x_m, w.y_m]);
    ctx.setLineDash([6, 4]); ctx.strokeStyle = "#222"; ctx.lineWidth = 1.2;
    polyline(ctx, v, pts);
    ctx.setLineDash([]);
    pts.forEach(([n, e], i) => {
      ctx.fillStyle = s && s.mission_current !== null && i < s.mission_current ? "#999" : "#222";
      ctx.beginPath(); ctx.arc(v.px(n), v.py(e), 2.5, 0, 2 * Math.PI); ctx.fill();
    });
  }
  const h = page.history;
  const track = [];
  for (let i = 0; i < h.x_m.length; i++) if (h.x_m[i] !== null) track.push([h.x_m[i], h.y_m[i]]);
  if (track.length > 1) { ctx.strokeStyle = "#1f6fd1"; ctx.lineWidth = 1.5; polyline(ctx, v, track); }
  if (s && s.body) drawBody(ctx, v, s, detailed);
}

function drawBody(ctx, v, s, detailed) {
  const b = s.body;
  const spine = b.spine;
  ctx.fillStyle = "rgba(90,107,124,0.85)"; ctx.strokeStyle = "#223"; ctx.lineWidth = 1;
  ctx.beginPath();
  b.outline.forEach(([n, e], i) => (i ? ctx.lineTo(v.px(n), v.py(e)) : ctx.moveTo(v.px(n), v.py(e))));
  ctx.closePath(); ctx.fill(); ctx.stroke();
  ctx.strokeStyle = "#223"; ctx.lineWidth = detailed ? 3 : 2;
  polyline(ctx, v, b.fluke);
  for (const f of b.flippers) polyline(ctx, v, f);
  if (detailed) {  // the links and their joints
    ctx.strokeStyle = "#fff"; ctx.lineWidth = 1; polyline(ctx, v, spine);
    ctx.fillStyle = "#ffcc33";
    for (const [n, e] of spine.slice(1, -1)) { ctx.beginPath(); ctx.arc(v.px(n), v.py(e), 2.5, 0, 2 * Math.PI); ctx.fill(); }
  }
  // heading (solid) and desired course (dashed) from the reported position
  const arrow = (deg, dash, colour) => {
    if (deg === null) return;
    const r = (deg * Math.PI) / 180, L = detailed ? 0.6 : 1.0;
    ctx.setLineDash(dash); ctx.strokeStyle = colour; ctx.lineWidth = 2;
    polyline(ctx, v, [[s.x_m, s.y_m], [s.x_m + L * Math.cos(r), s.y_m + L * Math.sin(r)]]);
    ctx.setLineDash([]);
  };
  arrow(s.heading_deg, [], "#c62828");
  arrow(s.course_deg, [5, 4], "#2e7d32");
}

function drawSide(s) {
  const c = $("side"), ctx = c.getContext("2d");
  ctx.clearRect(0, 0, c.width, c.height);
  ctx.fillStyle = "#556"; ctx.font = "12px sans-serif";
  ctx.fillText("side view: the pitch joints bend it (down is down)", 6, 14);
  if (!s || !s.body) return;
  const pts = s.body.side;  // body frame: x forward, z down [m]
  // scale: the body's length L across (the nose is L/2 ahead of the origin), and ±0.24 L of
  // heave (the tail stock's pitch joints at full amplitude) in height
  const length = 2 * pts[0][0];
  const k = Math.min((c.width - 40) / length, (c.height - 30) / (0.48 * length));
  const x0 = c.width / 2, z0 = 20 + (c.height - 20) / 2;
  ctx.strokeStyle = "#5a6b7c"; ctx.lineWidth = 6; ctx.lineCap = "round";
  ctx.beginPath();
  pts.forEach(([x, z], i) => (i ? ctx.lineTo(x0 + x * k, z0 + z * k) : ctx.moveTo(x0 + x * k, z0 + z * k)));
  ctx.stroke(); ctx.lineCap = "butt";
  ctx.fillStyle = "#ffcc33";
  for (const [x, z] of pts.slice(1, -1)) { ctx.beginPath(); ctx.arc(x0 + x * k, z0 + z * k, 2.5, 0, 2 * Math.PI); ctx.fill(); }
}

function drawCharts() {
  const c = $("charts"), ctx = c.getContext("2d");
  ctx.clearRect(0, 0, c.width, c.height);
  const h = page.history, t = h.t_s;
  const rows = [["xte_m", "XTE [m]", "#1f6fd1"], ["speed_mps", "speed [m/s]", "#2e7d32"], ["beta_deg", "β̂ [°]", "#b26a00"]];
  const rowH = c.height / rows.length, tEnd = t.length ? t[t.length - 1] : 0, tStart = tEnd - HISTORY_WINDOW_S;
  rows.forEach(([name, label, colour], r) => {
    const top = r * rowH, values = [];
    for (let i = 0; i < t.length; i++) if (t[i] >= tStart && h[name][i] !== null) values.push([t[i], h[name][i]]);
    let lo = Math.min(0, ...values.map((p) => p[1])), hi = Math.max(0, ...values.map((p) => p[1]));
    if (hi - lo < 1e-6) { hi += 0.1; lo -= 0.1; }
    const px = (tt) => 40 + ((tt - tStart) / HISTORY_WINDOW_S) * (c.width - 46);
    const py = (y) => top + rowH - 4 - ((y - lo) / (hi - lo)) * (rowH - 18);
    ctx.strokeStyle = "#dde"; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(40, py(0)); ctx.lineTo(c.width - 6, py(0)); ctx.stroke();
    ctx.fillStyle = "#556"; ctx.font = "11px sans-serif";
    ctx.fillText(`${label}  ${hi.toFixed(2)} … ${lo.toFixed(2)}`, 42, top + 11);
    if (values.length > 1) {
      ctx.strokeStyle = colour; ctx.lineWidth = 1.4; ctx.beginPath();
      values.forEach(([tt, y], i) => (i ? ctx.lineTo(px(tt), py(y)) : ctx.moveTo(px(tt), py(y))));
      ctx.stroke();
    }
  });
  ctx.fillStyle = "#556"; ctx.fillText(`last ${HISTORY_WINDOW_S} s`, 2, c.height - 4);
}

function draw() {
  const s = page.state, p = page.pool;
  const pool = $("pool"), ctx = pool.getContext("2d");
  ctx.clearRect(0, 0, pool.width, pool.height);
  const v = view(pool, p.x_m[0] - 0.4, p.x_m[1] + 0.4, p.y_m[0] - 0.4, p.y_m[1] + 0.4, 8);
  drawScene(ctx, v, s, false);
  ctx.fillStyle = "#556"; ctx.font = "12px sans-serif";
  ctx.fillText("north →", pool.width - 60, pool.height - 6);
  ctx.fillText("east ↓", 6, pool.height - 6);
  const close = $("closeup"), cctx = close.getContext("2d");
  cctx.clearRect(0, 0, close.width, close.height);
  if (s && s.x_m !== null) {
    const half = CLOSEUP_M / 2, tall = (half * close.height) / close.width;
    const cv = view(close, s.x_m - half, s.x_m + half, s.y_m - tall, s.y_m + tall, 0);
    drawScene(cctx, cv, s, true);
  }
  cctx.fillStyle = "#556"; cctx.font = "12px sans-serif";
  cctx.fillText("close up: heading — red, desired course — green dashed", 6, 14);
  drawSide(s);
  drawCharts();
  if (s && s.body) {  // what was drawn, for whoever checks the page
    page.frames += 1;
    pool.dataset.frames = String(page.frames);
    pool.dataset.drawnNose = s.body.spine[0].join(",");
  }
}

// -- replies and controls -------------------------------------------------------------------
function onReply(m) {
  const li = document.createElement("li");
  li.className = m.ok ? "ok" : "bad";
  li.dataset.action = m.action || "";
  li.dataset.ok = String(m.ok);
  li.textContent = `${m.action || "?"}: ${m.text}`;
  $("replies").prepend(li);
  const button = document.querySelector(`[data-pending="${m.id}"]`);
  if (button) { button.disabled = false; delete button.dataset.pending; }
}

function command(button, action, extra) {
  const id = page.nextId++;
  if (send({ type: "command", id, action, ...(extra || {}) })) {
    button.disabled = true;
    button.dataset.pending = String(id);
  } else {
    onReply({ id, action, ok: false, text: "not connected" });
  }
}

function wire() {
  const simple = { "btn-upload-paper": "upload_paper", "btn-arm": "arm", "btn-disarm": "disarm",
                   "btn-start": "start", "btn-hold": "hold" };
  for (const [id, action] of Object.entries(simple)) $(id).addEventListener("click", (e) => command(e.target, action));
  $("btn-upload-wpl").addEventListener("click", (e) => {
    const file = $("wpl-file").files[0];
    if (!file) { onReply({ action: "upload_wpl", ok: false, text: "choose a .waypoints file first" }); return; }
    file.text().then((text) => command(e.target, "upload_wpl", { text, filename: file.name }));
  });
  $("btn-param-set").addEventListener("click", (e) => {
    const value = Number($("param-value").value);
    command(e.target, "param_set", { name: $("param-name").value, value });
  });
  $("btn-play").addEventListener("click", () => {
    const playing = page.state && page.state.replay && page.state.replay.playing;
    send({ type: "replay", action: playing ? "pause" : "play" });
  });
  const slider = $("slider");
  slider.addEventListener("input", () => {
    page.sliding = true;
    const d = page.hello && page.hello.replay ? page.hello.replay.duration_s : 0;
    send({ type: "replay", action: "seek", t_s: (Number(slider.value) / 1000) * d });
  });
  slider.addEventListener("change", () => { page.sliding = false; });
  $("speed").addEventListener("change", (e) => send({ type: "replay", action: "speed", speed: Number(e.target.value) }));
}

function showReplay(r) {
  $("btn-play").textContent = r.playing ? "❚❚ pause" : "▶ play";
  if (!page.sliding) $("slider").value = String(r.duration_s ? Math.round((1000 * r.t_s) / r.duration_s) : 0);
  $("replay-time").textContent = `${r.t_s.toFixed(1)} / ${r.duration_s.toFixed(1)} s`;
}

wire();
draw();
connect();
