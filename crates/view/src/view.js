// The live view page's script, served as /view.js (no inline script: the page's Content
// Security Policy allows none). It draws with /draw.js, loaded before it.
"use strict";
// What tests read: JSON.stringify(window.xsheetView).
const state = window.xsheetView = {
  ready: false, connected: false, lastDrawnFrame: -1, lastReceivedFrame: -1,
  drawn: 0, late: 0, dropped: 0, maxLateMs: 0,
  delayDMs: null, // the pipeline's delay D, from the server's hello (null: none stated)
  leadMs: null,   // how far ahead of its due time the last frame arrived
  lastIdle: null, // the last idle motion drawn: {frame, kind, phase, liftPx, pose}
  idleDrawn: 0,   // frames drawn with an idle motion
  lastPose: null, // the eyes/brows layer of the last frame drawn
};
const canvas = document.getElementById("view");
let info = null;
let drawer = null; // XsheetDrawer, from /draw.js
let clockOffset = 0; // performance.now() at stream time 0

function draw(msg, drawAt) {
  const { pose, idle } = drawer.draw(msg);
  state.lastPose = pose;
  if (idle) {
    state.lastIdle = { frame: msg.frame, kind: idle.kind, phase: idle.phase, liftPx: idle.lift_px, pose };
    state.idleDrawn++;
  }
  document.getElementById("s-idle").textContent = idle
    ? idle.kind.replace("_", " ") + (idle.lift_px ? " +" + idle.lift_px + " px" : "")
    : "-";
  const lateMs = performance.now() - drawAt;
  const period = 1000 / info.fps;
  if (lateMs > period) state.late++;
  state.maxLateMs = Math.max(state.maxLateMs, lateMs);
  state.lastDrawnFrame = msg.frame;
  state.drawn++;
  document.getElementById("s-frame").textContent = msg.frame;
  const lateEl = document.getElementById("s-late");
  lateEl.textContent = state.late;
  lateEl.className = state.late ? "warn" : "";
}

function onFrame(msg) {
  if (state.lastReceivedFrame >= 0 && msg.frame > state.lastReceivedFrame + 1) {
    state.dropped += msg.frame - state.lastReceivedFrame - 1;
    const droppedEl = document.getElementById("s-dropped");
    droppedEl.textContent = state.dropped;
    droppedEl.className = "warn";
  }
  state.lastReceivedFrame = Math.max(state.lastReceivedFrame, msg.frame);
  state.leadMs = msg.lead_ms;
  document.getElementById("s-lead").textContent = (Math.round(msg.lead_ms) || 0).toFixed(0); // never "-0"
  const drawAt = clockOffset + msg.due_ms;
  const wait = drawAt - performance.now();
  if (wait <= 0) draw(msg, drawAt);
  else setTimeout(() => draw(msg, drawAt), wait);
}

function connect() {
  const ws = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws");
  ws.onmessage = (ev) => {
    const msg = JSON.parse(ev.data);
    if (msg.sync !== undefined) {
      clockOffset = performance.now() - msg.sync;
      state.delayDMs = typeof msg.delay_d_ms === "number" ? msg.delay_d_ms : null;
      document.getElementById("s-d").textContent =
        state.delayDMs === null ? "not set" : Math.round(state.delayDMs) + " ms";
      state.connected = true;
      document.getElementById("s-state").textContent = "connected";
      return;
    }
    onFrame(msg);
  };
  ws.onclose = () => {
    state.connected = false;
    document.getElementById("s-state").textContent = "disconnected";
  };
}

async function start() {
  const avatar = await window.xsheetLoadAvatar("");
  info = avatar.info;
  drawer = new window.XsheetDrawer(canvas, avatar);
  drawer.rest();
  state.ready = true;
  document.getElementById("s-state").textContent = "ready";
  connect();
}

start().catch((e) => {
  state.error = String(e);
  document.getElementById("s-state").textContent = "error: " + e;
});
