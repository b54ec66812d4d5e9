// Draws xsheet frames on a canvas exactly as xsheet_render::Drawer::draw does: the mouth picture
// (a keyframe, or an image of a strip between two keys), the eyes/brows layer the server names,
// and a shrug's lift. Shared by the live view's page and the chat's page (served as /draw.js).
"use strict";

// Loads an avatar's pictures: `base` is "" (the live view) or "/avatars/NAME" (the chat).
window.xsheetLoadAvatar = async function (base) {
  const load = (url) => new Promise((ok, fail) => {
    const img = new Image();
    img.onload = () => ok(img);
    img.onerror = () => fail(new Error("cannot load " + url));
    img.src = url;
  });
  const reply = await fetch(base + "/avatar.json");
  if (!reply.ok) throw new Error("cannot load " + base + "/avatar.json: " + reply.status);
  const info = await reply.json();
  const keys = {}, strips = {}, eyes = {};
  const jobs = [];
  for (let k = 1; k <= 8; k++) jobs.push(load(base + "/key/" + k + ".png").then((i) => { keys[k] = i; }));
  for (let a = 1; a <= 8; a++) {
    for (let b = a + 1; b <= 8; b++) {
      jobs.push(load(base + "/strip/" + a + "-" + b + ".png").then((i) => { strips[a + "-" + b] = i; }));
    }
  }
  for (const p of info.poses) jobs.push(load(base + "/eyes/" + p + ".png").then((i) => { eyes[p] = i; }));
  await Promise.all(jobs);
  return { info, keys, strips, eyes };
};

// A drawer of one avatar's frames on one canvas.
window.XsheetDrawer = function (canvas, avatar) {
  const info = avatar.info;
  const [w, h] = info.size;
  const STRIP_LEN = info.strip_len || 6;
  canvas.width = w;
  canvas.height = h;
  const ctx = canvas.getContext("2d");
  // Each frame is composed here (mouth, then eyes), then copied to the canvas, lifted for a shrug.
  const buf = document.createElement("canvas");
  buf.width = w;
  buf.height = h;
  const bctx = buf.getContext("2d");
  // Whole-pixel copies: the repeated bottom row must not be smoothed.
  ctx.imageSmoothingEnabled = false;
  bctx.imageSmoothingEnabled = false;

  // The picture a frame shows: xsheet_core::strip_image. Strips are stored low key first;
  // blending from the high key reads the strip backwards (image 5 - offset). A hold shows the
  // keyframe.
  function stripImage(from, to, offset) {
    const last = STRIP_LEN - 1;
    offset = Math.min(offset, last);
    if (from === to || offset === 0) return { key: from };
    if (offset === last) return { key: to };
    if (from < to) return { low: from, high: to, index: offset };
    return { low: to, high: from, index: last - offset };
  }

  // The eyes/brows layer: the server names it (the offline renderer's choice, idle poses
  // included); the fallback is for a server that does not.
  function poseOf(msg) {
    if (msg.pose && avatar.eyes[msg.pose]) return msg.pose;
    if (msg.emotion && avatar.eyes[msg.emotion]) return msg.emotion;
    if (msg.eyes === "half") return "half";
    if (msg.eyes === "blink") return "closed";
    return "open";
  }

  // Copies the composed frame to the canvas moved up by `dy` whole pixels, the bottom row
  // repeated below: xsheet_render's lift_up, which the offline renderer applies for a shrug.
  function blit(dy) {
    ctx.clearRect(0, 0, w, h); // the renderer replaces the picture, it does not draw over it
    if (!(dy > 0 && dy < h)) {
      ctx.drawImage(buf, 0, 0);
      return;
    }
    ctx.drawImage(buf, 0, dy, w, h - dy, 0, 0, w, h - dy);
    ctx.drawImage(buf, 0, h - 1, w, 1, 0, h - dy, w, dy);
  }

  // Draws a frame message; returns the pose drawn and the idle motion shown (or null).
  this.draw = function (msg) {
    const im = stripImage(msg.from, msg.to, msg.offset);
    bctx.clearRect(0, 0, w, h);
    if (im.key !== undefined) {
      bctx.drawImage(avatar.keys[im.key], 0, 0, w, h);
    } else {
      bctx.drawImage(avatar.strips[im.low + "-" + im.high], im.index * w, 0, w, h, 0, 0, w, h);
    }
    // The renderer falls back to the open eyes for a pose the avatar lacks.
    const pose = avatar.eyes[poseOf(msg)] ? poseOf(msg) : "open";
    const layer = avatar.eyes[pose];
    if (layer) bctx.drawImage(layer, 0, 0, w, h);
    const idle = msg.idle || null;
    blit(idle ? idle.lift_px : 0);
    return { pose, idle };
  };

  // The avatar at rest: keyframe 1, eyes open.
  this.rest = function () {
    this.draw({ from: 1, to: 1, offset: 0, pose: "open", idle: null });
  };
};
