// The chat page: enters a room, shows each participant's avatar, plays every spoken message
// with its frames, records voice messages. Everything a user wrote is shown with textContent.
"use strict";

// What tests read: JSON.stringify(window.xsheetChat).
const state = window.xsheetChat = {
  ready: false, joined: false, closed: false, you: null, room: null, upload: null,
  errors: [],        // {code, error} from the server or the page
  messages: [],      // {id, from, name, kind, text, startMs, frames}
  history: [],       // what the welcome said
  accepted: [],      // {id, ref, kind}
  participants: {},  // id -> {id, name, avatar, voice}
  audio: {},         // msg id -> {bytes, duration, scheduledInMs, started, late, contextState, ended}
  frames: { received: 0, drawn: 0, arrivedLate: 0, minLeadMs: null, drawnLate: 0 },
  perMsg: {},        // msg id -> {received, minLeadMs, drawn}
  poses: {},         // pose name -> frames drawn with it
  idle: { received: 0, drawn: 0, kinds: {} },
  lastDrawn: {},     // participant id -> {msg, frame, pose, idle}
  sampleEvery: 0,    // when > 0: keep the canvas of every n-th frame of a message, and of each new pose
  samples: [],       // {who, msg, frame, pose, png}
};

const $ = (id) => document.getElementById(id);
let lists = null;
const avatars = {};      // name -> loaded pictures
const figures = {};      // participant id -> {fig, canvas, drawer}
let clockOffset = 0;     // performance.now() at stream time 0
let ws = null;
let audioContext = null;

function showError(code, text) {
  state.errors.push({ code, error: text });
  $("errors").textContent = text;
}

function audio() {
  if (!audioContext) audioContext = new (window.AudioContext || window.webkitAudioContext)();
  if (audioContext.state === "suspended") audioContext.resume();
  return audioContext;
}

function fromBase64(text) {
  const bin = atob(text);
  const out = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
  return out;
}

function option(select, value, label) {
  const o = document.createElement("option");
  o.value = value;
  o.textContent = label;
  select.appendChild(o);
}

function addParticipant(p) {
  state.participants[p.id] = p;
  if (figures[p.id]) return;
  const fig = document.createElement("figure");
  const canvas = document.createElement("canvas");
  canvas.id = "avatar-" + p.id;
  const cap = document.createElement("figcaption");
  cap.textContent = p.name + (p.id === state.you ? " (you)" : "");
  fig.appendChild(canvas);
  fig.appendChild(cap);
  $("people").appendChild(fig);
  const pictures = avatars[p.avatar];
  const drawer = pictures ? new window.XsheetDrawer(canvas, pictures) : null;
  if (drawer) drawer.rest();
  figures[p.id] = { fig, canvas, drawer };
}

function removeParticipant(id) {
  delete state.participants[id];
  const f = figures[id];
  if (f) f.fig.remove();
  delete figures[id];
}

function logLine(name, text, earlier) {
  const li = document.createElement("li");
  if (earlier) li.className = "earlier";
  const who = document.createElement("span");
  who.className = "who";
  who.textContent = name;
  const what = document.createElement("span");
  what.textContent = text;
  li.appendChild(who);
  li.appendChild(what);
  $("log").appendChild(li);
  $("log").scrollTop = $("log").scrollHeight;
}

function drawFrame(msg) {
  const f = figures[msg.who];
  if (!f || !f.drawer) return;
  const { pose, idle } = f.drawer.draw(msg);
  state.frames.drawn++;
  const dueAt = clockOffset + msg.due_ms;
  if (performance.now() - dueAt > 1000 / lists.fps) state.frames.drawnLate++;
  state.poses[pose] = (state.poses[pose] || 0) + 1;
  state.lastDrawn[msg.who] = { msg: msg.msg, frame: msg.frame, pose, idle: idle ? idle.kind : null };
  if (msg.msg === null) {
    state.idle.drawn++;
    if (idle) state.idle.kinds[idle.kind] = (state.idle.kinds[idle.kind] || 0) + 1;
  } else {
    const m = state.perMsg[msg.msg];
    if (m) {
      m.drawn++;
      if (state.sampleEvery > 0 && (msg.frame % state.sampleEvery === 0 || !m.poses[pose])) {
        state.samples.push({ who: msg.who, msg: msg.msg, frame: msg.frame, pose, png: f.canvas.toDataURL("image/png") });
      }
      m.poses[pose] = true;
    }
  }
  f.fig.className = msg.msg !== null ? "speaking" : "";
}

function onFrame(msg) {
  const lead = clockOffset + msg.due_ms - performance.now();
  if (msg.msg === null) {
    state.idle.received++;
  } else {
    state.frames.received++;
    if (lead < 0) state.frames.arrivedLate++;
    state.frames.minLeadMs = state.frames.minLeadMs === null ? lead : Math.min(state.frames.minLeadMs, lead);
    const m = state.perMsg[msg.msg];
    if (m) {
      m.received++;
      m.minLeadMs = m.minLeadMs === null ? lead : Math.min(m.minLeadMs, lead);
    }
  }
  if (lead <= 0) drawFrame(msg);
  else setTimeout(() => drawFrame(msg), lead);
}

async function playSpeech(msg) {
  const record = { bytes: 0, duration: null, scheduledInMs: null, started: false, late: false, contextState: null, ended: false };
  state.audio[msg.id] = record;
  try {
    const data = fromBase64(msg.audio.slice(msg.audio.indexOf(",") + 1));
    record.bytes = data.length;
    const ctx = audio();
    const buffer = await ctx.decodeAudioData(data.buffer);
    record.duration = buffer.duration;
    const src = ctx.createBufferSource();
    src.buffer = buffer;
    src.connect(ctx.destination);
    const inMs = clockOffset + msg.start_ms - performance.now();
    record.scheduledInMs = inMs;
    record.late = inMs < 0;
    src.onended = () => { record.ended = true; };
    src.start(ctx.currentTime + Math.max(0, inMs) / 1000);
    record.started = true;
    record.contextState = ctx.state;
  } catch (e) {
    showError("audio", "cannot play message " + msg.id + ": " + e);
  }
}

function onMessage(msg) {
  state.messages.push({ id: msg.id, from: msg.from, name: msg.name, kind: msg.kind, text: msg.text, startMs: msg.start_ms, frames: msg.frames });
  state.perMsg[msg.id] = { received: 0, minLeadMs: null, drawn: 0, poses: {} };
  logLine(msg.name, (msg.kind === "voice" ? "🎤 " : "") + msg.text, false);
  playSpeech(msg);
}

function onServer(ev) {
  let msg;
  try {
    msg = JSON.parse(ev.data);
  } catch (e) {
    showError("page", "the server sent something that is not JSON");
    return;
  }
  switch (msg.type) {
    case "frame": onFrame(msg); break;
    case "message": onMessage(msg); break;
    case "welcome":
      clockOffset = performance.now() - msg.sync;
      state.you = msg.you;
      state.room = msg.room;
      state.upload = msg.upload;
      state.history = msg.history;
      state.joined = true;
      $("join").classList.add("hidden");
      $("chat").classList.remove("hidden");
      for (const p of msg.participants) addParticipant(p);
      for (const h of msg.history) logLine(h.name, h.text, true);
      break;
    case "joined": addParticipant(msg.participant); break;
    case "left": removeParticipant(msg.id); break;
    case "accepted": state.accepted.push({ id: msg.id, ref: msg.ref, kind: msg.kind }); break;
    case "error": showError(msg.code, msg.error); break;
    default: break;
  }
}

function enter(room, token, name, avatar, voice) {
  audio(); // made on the click, so that it may play
  ws = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws");
  ws.onopen = () => ws.send(JSON.stringify({ type: "join", room, token, name, avatar, voice }));
  ws.onmessage = onServer;
  ws.onclose = () => {
    state.closed = true;
    state.joined = false;
  };
}

function say(text, ref) {
  if (!ws || ws.readyState !== WebSocket.OPEN) return false;
  ws.send(JSON.stringify({ type: "say", text, ref: ref === undefined ? null : ref }));
  return true;
}

// Mono float samples as a 16-bit PCM WAV file.
function encodeWav(samples, rate) {
  const out = new DataView(new ArrayBuffer(44 + samples.length * 2));
  const put = (at, s) => { for (let i = 0; i < s.length; i++) out.setUint8(at + i, s.charCodeAt(i)); };
  put(0, "RIFF"); out.setUint32(4, 36 + samples.length * 2, true); put(8, "WAVE");
  put(12, "fmt "); out.setUint32(16, 16, true); out.setUint16(20, 1, true); out.setUint16(22, 1, true);
  out.setUint32(24, rate, true); out.setUint32(28, rate * 2, true); out.setUint16(32, 2, true);
  out.setUint16(34, 16, true); put(36, "data"); out.setUint32(40, samples.length * 2, true);
  for (let i = 0; i < samples.length; i++) {
    const s = Math.max(-1, Math.min(1, samples[i]));
    out.setInt16(44 + i * 2, s < 0 ? s * 32768 : s * 32767, true);
  }
  return out.buffer;
}

// Linear resampling to 16 kHz.
function to16k(samples, rate) {
  if (rate === 16000) return samples;
  const n = Math.floor(samples.length * 16000 / rate);
  const out = new Float32Array(n);
  for (let i = 0; i < n; i++) {
    const x = i * rate / 16000, j = Math.floor(x), t = x - j;
    out[i] = samples[j] * (1 - t) + (samples[Math.min(j + 1, samples.length - 1)] || 0) * t;
  }
  return out;
}

// Uploads a voice message (WAV bytes) with its text, if any; resolves to the server's answer.
async function sendVoice(wav, text) {
  const headers = { "Authorization": "Bearer " + state.upload, "Content-Type": "audio/wav" };
  if (text) headers["X-Xsheet-Text"] = encodeURIComponent(text);
  const reply = await fetch("/api/voice", { method: "POST", headers, body: wav });
  const body = await reply.json().catch(() => ({}));
  if (!reply.ok) showError("voice", body.error || ("upload refused: " + reply.status));
  return { status: reply.status, body };
}

let recording = null;
async function toggleRecording() {
  if (recording) {
    const { stream, node, source, chunks, rate } = recording;
    recording = null;
    node.disconnect();
    source.disconnect();
    stream.getTracks().forEach((t) => t.stop());
    $("record").textContent = "Record";
    let length = 0;
    for (const c of chunks) length += c.length;
    const all = new Float32Array(length);
    let at = 0;
    for (const c of chunks) { all.set(c, at); at += c.length; }
    const text = $("text").value.trim();
    $("text").value = "";
    await sendVoice(encodeWav(to16k(all, rate), 16000), text);
    return;
  }
  try {
    const stream = await navigator.mediaDevices.getUserMedia({ audio: true });
    const ctx = audio();
    const source = ctx.createMediaStreamSource(stream);
    const node = ctx.createScriptProcessor(4096, 1, 1);
    const chunks = [];
    node.onaudioprocess = (e) => chunks.push(new Float32Array(e.inputBuffer.getChannelData(0)));
    source.connect(node);
    node.connect(ctx.destination);
    recording = { stream, node, source, chunks, rate: ctx.sampleRate };
    $("record").textContent = "Stop and send";
  } catch (e) {
    showError("record", "cannot record: " + e);
  }
}

// Makes the room named in the form; its token fills the form and the page's link, to share.
async function makeRoom() {
  const reply = await fetch("/api/rooms", {
    method: "POST",
    headers: { "Content-Type": "application/json" },
    body: JSON.stringify({ name: $("room").value }),
  });
  const body = await reply.json().catch(() => ({}));
  if (!reply.ok) {
    showError("room", body.error || ("no room: " + reply.status));
    return;
  }
  $("token").value = body.token;
  location.hash = "room=" + encodeURIComponent(body.room) + "&token=" + body.token;
  $("share").textContent = "Share this link to let others in: " + location.href;
}

window.xsheetChatApi = { enter, say, sendVoice, encodeWav, to16k };

async function start() {
  const reply = await fetch("/api/lists");
  lists = await reply.json();
  for (const a of lists.avatars) {
    option($("avatar"), a, a);
    avatars[a] = await window.xsheetLoadAvatar("/avatars/" + encodeURIComponent(a));
  }
  for (const v of lists.voices) option($("voice"), v.id, v.id + " — " + v.description);
  $("emotions").textContent = "tags: " + lists.emotions.map((e) => "<" + e + ">").join(" ");
  $("text").maxLength = lists.limits.text_chars;
  const params = new URLSearchParams(location.hash.slice(1));
  if (params.get("room")) $("room").value = params.get("room");
  if (params.get("token")) $("token").value = params.get("token");
  $("join").addEventListener("submit", (e) => {
    e.preventDefault();
    enter($("room").value, $("token").value, $("name").value, $("avatar").value, $("voice").value);
  });
  $("say").addEventListener("submit", (e) => {
    e.preventDefault();
    const t = $("text").value;
    if (t.trim() && say(t)) $("text").value = "";
  });
  $("record").addEventListener("click", toggleRecording);
  $("new-room").addEventListener("click", makeRoom);
  state.ready = true;
}

start().catch((e) => showError("page", "the page did not start: " + e));
