// Shared by the explorer's pages: the navigation bar, the JSON API, number
// formatting, and drawing trajectories on a canvas in world coordinates (metres, y up).

// The pages, in the bar's order (the server's routes: vecmech/explorer/app.py).
const PAGES = [
  ["/", "vecmech explorer"], ["/projectile", "Projectile"], ["/launch", "Launch angle"],
  ["/bounce", "Bouncing ball"], ["/orbits", "Orbits"], ["/pendulum", "Pendulum"], ["/ramp", "Ramp"], ["/charges", "Charges"], ["/collisions", "Collision lab"], ["/vectors", "Vectors"], ["/scenario", "Scenario"],
];
const bar = document.getElementById("nav");
if (bar) {
  for (const [path, label] of PAGES) {
    const a = document.createElement("a");
    a.href = path;
    a.textContent = label;
    if (path === window.location.pathname) a.className = "here";
    bar.appendChild(a);
  }
}

// While the server compiles the pages' kernels (its first start on a machine), a
// line under the bar says how far it has come; the runs take the numpy engine
// meanwhile (GET /api/status: vecmech/explorer/warmup.py).
const warmup = document.createElement("p");
warmup.id = "warmup";
warmup.className = "warmup";
warmup.hidden = true;
if (bar) bar.after(warmup);

async function watchWarmUp() {
  let s;
  try {
    s = await (await fetch("/api/status")).json();
  } catch {
    warmup.hidden = true;
    return;
  }
  warmup.hidden = !s.compiling;
  if (!s.compiling) return;
  const left = s.remaining_s === null ? "a few minutes in all" : `about ${Math.ceil(s.remaining_s)} s left`;
  warmup.textContent = `Compiling the explorer's kernels, once for this machine: ${s.parts_done} of ` +
    `${s.parts} parts done after ${Math.round(s.elapsed_s)} s, ${left}. Until then the runs take ` +
    "the numpy engine: the same answers, more slowly.";
  setTimeout(watchWarmUp, 2000);
}
watchWarmUp();

// A run that cannot be trusted (its numerical energy error, a drag that gave
// energy, a step too long for a force: the summary's warnings) says so in a line
// under the bar, for as long as its answer is the one shown.
const warnings = document.createElement("ul");
warnings.id = "warnings";
warnings.className = "warnings";
warnings.hidden = true;
if (bar) warmup.after(warnings);

function showWarnings(data) {
  const list = (data && data.summary && data.summary.warnings) || [];
  warnings.replaceChildren(...list.map((text) => {
    const li = document.createElement("li");
    li.textContent = `Warning: ${text}.`;
    return li;
  }));
  warnings.hidden = list.length === 0;
}

// A request in flight dims what the page shows (the answer to the request before),
// so that an answer on the screen is never taken for the one being computed.
let inFlight = 0;

export async function api(path, body) {
  inFlight += 1;
  document.body.classList.add("busy");
  try {
    const response = await fetch(path, {
      method: "POST",
      headers: { "Content-Type": "application/json" },
      body: JSON.stringify(body),
    });
    const data = await response.json();
    if (data && data.summary) showWarnings(data);
    return { status: response.status, data };
  } finally {
    inFlight -= 1;
    if (inFlight === 0) document.body.classList.remove("busy");
  }
}

// A page's run of its scenario `toml` (asking for the arrays `fields`, and the pair
// laws' `field` where given: {points, records}): the answer, or null where the
// server refused it. The page's #error line says why, or a failed run's message;
// its #toml (where it has one) shows the file.
export async function runPage(toml, fields, field = undefined) {
  const { status, data } = await api("/api/run", { scenario: toml, fields, field });
  const error = document.getElementById("error");
  if (status !== 200) { error.textContent = errorText(data.error); return null; }
  error.textContent = data.summary.status === "failed" ? data.summary.message : "";
  const shown = document.getElementById("toml");
  if (shown) shown.textContent = toml;
  return data;
}

// Below this fraction of its scale a value is rounding, and is shown as 0.
export const ROUNDING = 1e-12;

// x to `digits` significant digits; 0 where |x| is below ROUNDING of `scale` (given).
// A page's update, run one at a time: the calls made while one runs come down to
// one, run when it ends with the settings of then. A dragged slider so shows an
// answer for each settings the server had time for, in order (a picture that
// follows the drag), where dropping every answer but the last showed only the end.
export function coalesced(update) {
  let running = false, again = false;
  return async function refresh() {
    if (running) { again = true; return; }
    running = true;
    try {
      do { again = false; await update(); } while (again);
    } finally {
      running = false;
    }
  };
}

export function fmt(x, digits = 4, scale = 0) {
  if (x === null || x === undefined || !Number.isFinite(x)) return "–";
  if (scale > 0 && Math.abs(x) < ROUNDING * scale) return "0";
  // trailing zeros of the mantissa's fraction go; those of an integer or an exponent stay
  const [mantissa, exponent] = Number(x).toPrecision(digits).split("e");
  const trimmed = mantissa.includes(".") ? mantissa.replace(/\.?0+$/, "") : mantissa;
  return exponent === undefined ? trimmed : `${trimmed}e${exponent}`;
}

// Energy bars in the element `el`: kinetic `ke`, potential `pe` (above its least),
// the `heat` friction made where given, and their total (J), each as a share of `top`.
export function energyBars(el, ke, pe, top, heat = null) {
  const bar = (label, value, colour) =>
    `<div style="width:${Math.max(0, (100 * value) / top)}%;background:${colour}">${label} ${fmt(value, 4)} J</div>`;
  const made = heat === null ? "" : bar("heat", heat, "#c80");
  el.innerHTML = bar("kinetic", ke, "#c33") + bar("potential", pe, "#36c") + made +
    bar("total", ke + pe + (heat ?? 0), "#555");
}

export function errorText(error) {
  return error.field ? `${error.field}: ${error.message}` : error.message;
}

// A view of world rectangle [x0, x1] x [y0, y1] on the canvas, same scale both ways,
// magnified by the canvas's zoom (its tools' + and − buttons, or the mouse wheel
// about the pointer; "fit" goes back). The canvas keeps its latest view, which its
// measuring tape and its zoom read, and `data-zoom` is the magnification.
export function view(canvas, x0, x1, y0, y1, pad = 30) {
  const w = canvas.width, h = canvas.height;
  const fit = Math.min((w - 2 * pad) / Math.max(x1 - x0, 1e-9), (h - 2 * pad) / Math.max(y1 - y0, 1e-9));
  // the world point at the canvas's centre when it is not zoomed
  const cx0 = x0 + (w / 2 - pad) / fit, cy0 = y0 + (h / 2 - pad) / fit;
  const z = () => canvas.zoom || null;
  const v = {
    get s() { const Z = z(); return Z ? fit * Z.f : fit; },
    centre: () => { const Z = z(); return Z ? [Z.cx, Z.cy] : [cx0, cy0]; },
    px: (x) => { const Z = z(); return Z ? w / 2 + (x - Z.cx) * fit * Z.f : pad + (x - x0) * fit; },
    py: (y) => { const Z = z(); return Z ? h / 2 - (y - Z.cy) * fit * Z.f : h - pad - (y - y0) * fit; },
    wx: (px) => { const Z = z(); return Z ? Z.cx + (px - w / 2) / (fit * Z.f) : x0 + (px - pad) / fit; },
    wy: (py) => { const Z = z(); return Z ? Z.cy - (py - h / 2) / (fit * Z.f) : y0 + (h - pad - py) / fit; },
  };
  canvas.vecmechView = v;
  tools(canvas);
  return v;
}

// Magnify the canvas's picture `by` times about the world point `at` (the centre
// when not given), which stays where it is on the canvas; by = 0 fits it again.
function zoom(canvas, by, at = null) {
  const v = canvas.vecmechView;
  if (!v) return;
  if (by === 0) canvas.zoom = null;
  else {
    const [cx, cy] = v.centre(), [px, py] = at || [cx, cy];
    const f = Math.min(Math.max((canvas.zoom ? canvas.zoom.f : 1) * by, 0.05), 1e4);
    const k = f / (canvas.zoom ? canvas.zoom.f : 1);
    canvas.zoom = { f, cx: px - (px - cx) / k, cy: py - (py - cy) / k };
  }
  canvas.dataset.zoom = String(canvas.zoom ? canvas.zoom.f : 1);
  if (canvas.redraw) canvas.redraw();
}

// The tools over a canvas in metres, in its corner: a measuring tape, the vectors'
// components, and the zoom (a canvas marked `data-no-tape` has none).
function tools(canvas) {
  if (canvas.tape || "noTape" in canvas.dataset) return;
  const holder = document.createElement("div");
  holder.className = "tape-holder";
  canvas.replaceWith(holder);
  const bar = document.createElement("div");
  bar.className = "tools";
  const button = (label, cls, title) => {
    const b = document.createElement("button");
    b.type = "button"; b.className = cls; b.textContent = label; b.title = title;
    bar.append(b);
    return b;
  };
  const layer = tapeLayer(canvas, button("tape", "tape-button", "measure a length: drag across the picture"));
  componentsToggle(canvas, button("components", "components-button", "draw each vector's x and y components"));
  button("+", "zoom-in", "zoom in").addEventListener("click", () => zoom(canvas, 2));
  button("−", "zoom-out", "zoom out").addEventListener("click", () => zoom(canvas, 0.5));
  button("fit", "zoom-fit", "the whole picture").addEventListener("click", () => zoom(canvas, 0));
  holder.append(canvas, layer, bar);
  canvas.dataset.zoom = "1";
  holder.addEventListener("wheel", (event) => {
    event.preventDefault();
    const v = canvas.vecmechView, [px, py] = onCanvas(layer, event);
    zoom(canvas, event.deltaY < 0 ? 1.25 : 0.8, [v.wx(px), v.wy(py)]);
  }, { passive: false });
}

// Where a pointer `event` is on `canvas`, in its own pixels.
function onCanvas(canvas, event) {
  const box = canvas.getBoundingClientRect();
  return [((event.clientX - box.left) * canvas.width) / box.width, ((event.clientY - box.top) * canvas.height) / box.height];
}

// The components' button: each arrow is then drawn with its x and y components
// (`data-components` "on").
function componentsToggle(canvas, button) {
  button.addEventListener("click", () => {
    const on = canvas.dataset.components !== "on";
    canvas.dataset.components = on ? "on" : "off";
    button.classList.toggle("on", on);
    if (canvas.redraw) canvas.redraw();
  });
}

// The measuring tape's layer over `canvas`: its button turns it on, and a drag
// then draws a line with its length (in the canvas's latest view) on the layer, so
// the page's picture is left as it is; the layer's `data-tape` is the length.
function tapeLayer(canvas, button) {
  const layer = document.createElement("canvas");
  layer.width = canvas.width; layer.height = canvas.height;
  layer.className = "tape";
  canvas.tape = { layer, on: false, from: null };
  const tape = canvas.tape, ctx = layer.getContext("2d");
  button.addEventListener("click", () => {
    tape.on = !tape.on;
    layer.style.pointerEvents = tape.on ? "auto" : "none";
    button.classList.toggle("on", tape.on);
    if (!tape.on) ctx.clearRect(0, 0, layer.width, layer.height);
  });
  layer.addEventListener("pointerdown", (event) => { tape.from = onCanvas(layer, event); });
  layer.addEventListener("pointermove", (event) => {
    if (!tape.from || !canvas.vecmechView) return;
    const v = canvas.vecmechView, [ax, ay] = tape.from, [bx, by] = onCanvas(layer, event);
    const length = Math.hypot(v.wx(bx) - v.wx(ax), v.wy(by) - v.wy(ay));
    ctx.clearRect(0, 0, layer.width, layer.height);
    ctx.strokeStyle = "#b60"; ctx.fillStyle = "#b60"; ctx.lineWidth = 2; ctx.setLineDash([8, 4]);
    ctx.beginPath(); ctx.moveTo(ax, ay); ctx.lineTo(bx, by); ctx.stroke(); ctx.setLineDash([]);
    ctx.font = "bold 13px sans-serif";
    ctx.fillText(`${fmt(length, 4)} m`, (ax + bx) / 2 + 6, (ay + by) / 2 - 6);
    layer.dataset.tape = String(length);
  });
  window.addEventListener("pointerup", () => { tape.from = null; });
  return layer;
}

// A step between ticks for a span of `span`: 1, 2 or 5 times a power of ten, about
// `count` ticks across.
function tickStep(span, count = 6) {
  const raw = span / count, power = 10 ** Math.floor(Math.log10(raw));
  return [1, 2, 5, 10].map((m) => m * power).find((s) => s >= raw);
}

// Light grid lines and labelled ticks (values in `unit`) along the canvas's left and
// bottom edges for the world view `v`; the canvas's `data-axes` lists them. A
// picture starts with its axes: the list of arrows drawn on it starts again.
export function axes(ctx, v, canvas, unit = "m") {
  canvas.drawnArrows = [];
  const x0 = v.wx(0), x1 = v.wx(canvas.width), y0 = v.wy(canvas.height), y1 = v.wy(0);
  const ticks = (lo, hi) => {
    const s = tickStep(hi - lo), out = [];
    for (let k = Math.ceil(lo / s); k * s <= hi; k++) out.push(Number((k * s).toPrecision(12)));
    return out;
  };
  const xs = ticks(x0, x1), ys = ticks(y0, y1);
  ctx.save();
  ctx.strokeStyle = "#00000012"; ctx.lineWidth = 1;
  ctx.fillStyle = "#777"; ctx.font = "11px sans-serif";
  for (const x of xs) {
    ctx.beginPath(); ctx.moveTo(v.px(x), 0); ctx.lineTo(v.px(x), canvas.height); ctx.stroke();
    ctx.fillText(`${x} ${unit}`, v.px(x) + 2, canvas.height - 4);
  }
  for (const y of ys) {
    ctx.beginPath(); ctx.moveTo(0, v.py(y)); ctx.lineTo(canvas.width, v.py(y)); ctx.stroke();
    ctx.fillText(`${y} ${unit}`, 3, v.py(y) - 2);
  }
  ctx.restore();
  canvas.dataset.axes = JSON.stringify({ x: xs, y: ys, unit });
}

export function bounds(paths, floor = 0) {
  let x0 = 0, x1 = 1, y0 = floor, y1 = 1;
  for (const p of paths) for (const [x, y] of p) {
    x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y);
  }
  return [x0, x1, y0, y1];
}

export function polyline(ctx, v, points, style, width = 2) {
  ctx.strokeStyle = style; ctx.lineWidth = width; ctx.beginPath();
  points.forEach(([x, y], i) => (i ? ctx.lineTo(v.px(x), v.py(y)) : ctx.moveTo(v.px(x), v.py(y))));
  ctx.stroke();
}

// An arrow from world point (x, y) along (dx, dy) (in the vector's own unit),
// `scale` pixels a unit, with its `label` at the head; with the canvas's components
// on, its x and y components too (dashed, thinner). Each arrow drawn since the
// picture's axes is listed in the canvas's `drawnArrows` ({label, dx, dy, part}).
export function arrow(ctx, v, x, y, dx, dy, style, scale, label = "") {
  const canvas = ctx.canvas;
  if (canvas.dataset.components === "on" && dx !== 0 && dy !== 0) {
    ctx.save(); ctx.setLineDash([4, 3]); ctx.globalAlpha = 0.7;
    const part = (axis) => (label.length > 2 ? `${label} (${axis})` : `${label}${axis}`);
    head(ctx, v, x, y, dx, 0, style, scale, label && part("x"), 1);
    head(ctx, v, x + dx * (scale / v.s), y, 0, dy, style, scale, label && part("y"), 1);
    ctx.restore();
    (canvas.drawnArrows ||= []).push({ label, dx, dy: 0, part: "x" }, { label, dx: 0, dy, part: "y" });
  }
  head(ctx, v, x, y, dx, dy, style, scale, label, 2);
  (canvas.drawnArrows ||= []).push({ label, dx, dy, part: "" });
}

function head(ctx, v, x, y, dx, dy, style, scale, label, width) {
  const x1 = v.px(x), y1 = v.py(y), x2 = x1 + dx * scale, y2 = y1 - dy * scale;
  ctx.strokeStyle = style; ctx.fillStyle = style; ctx.lineWidth = width;
  ctx.beginPath(); ctx.moveTo(x1, y1); ctx.lineTo(x2, y2); ctx.stroke();
  const a = Math.atan2(y2 - y1, x2 - x1), tip = 4 + 2 * width;
  ctx.beginPath(); ctx.moveTo(x2, y2);
  ctx.lineTo(x2 - tip * Math.cos(a - 0.4), y2 - tip * Math.sin(a - 0.4));
  ctx.lineTo(x2 - tip * Math.cos(a + 0.4), y2 - tip * Math.sin(a + 0.4));
  ctx.fill();
  if (label) {
    ctx.font = width > 1 ? "bold 12px sans-serif" : "11px sans-serif";
    ctx.fillText(label, x2 + 4 * Math.cos(a) + 3, y2 + 4 * Math.sin(a) - 3);
  }
}

// The paths of a run's trajectory: one list of [x, y] a particle.
export function paths(trajectory) {
  const n = trajectory.names.length;
  const out = [];
  for (let i = 0; i < n; i++) out.push(trajectory.x.map((row) => [row[i][0], row[i].length > 1 ? row[i][1] : 0]));
  return out;
}

export function download(name, text, type = "text/plain") {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  a.click();
  URL.revokeObjectURL(a.href);
}

// The page that opens a scenario: the scenario page with the TOML in the fragment.
export function scenarioLink(toml) {
  return "/scenario#" + encodeURIComponent(toml);
}

// Animate markers along paths (world points, one list a body) in time with the
// trajectory's times `t` (seconds, played at `speed` x real time), drawing
// `background()` under them and `overlay(k)` (k the record shown) over them each
// frame; a new call replaces the last animation. Under the canvas a playback bar
// (made once a canvas) plays and pauses, steps one recorded point at a time, goes
// back to the start, and slows the motion down; the canvas's `data-k` is the
// record shown.
let frame = null;
const playback = { playing: true, rate: 1, draw: null, replay: null };

function playbackBar(canvas) {
  const holder = canvas.parentElement.classList.contains("tape-holder") ? canvas.parentElement : canvas;
  let bar = holder.parentElement.querySelector(".playback");
  if (bar) return bar;
  bar = document.createElement("div");
  bar.className = "playback";
  bar.innerHTML = '<button type="button" data-do="restart">start</button>' +
    '<button type="button" data-do="play">pause</button>' +
    '<button type="button" data-do="step">step</button>' +
    '<label>speed <select data-do="rate"><option value="1">1x</option><option value="0.5">0.5x</option>' +
    '<option value="0.25">0.25x</option><option value="0.1">0.1x</option></select></label>';
  holder.insertAdjacentElement("afterend", bar);
  const play = bar.querySelector('[data-do="play"]');
  const show = () => { play.textContent = playback.playing ? "pause" : "play"; };
  play.addEventListener("click", () => { playback.playing = !playback.playing; show(); if (playback.replay) playback.replay(); });
  bar.querySelector('[data-do="step"]').addEventListener("click", () => {
    playback.playing = false; show();
    if (playback.draw) playback.draw(1);
  });
  bar.querySelector('[data-do="restart"]').addEventListener("click", () => { if (playback.draw) playback.draw(-Infinity); });
  bar.querySelector('[data-do="rate"]').addEventListener("change", (event) => { playback.rate = Number(event.target.value); });
  return bar;
}

export function animate(canvas, v, t, paths, background, colours = ["#000"], speed = 1, overlay = null) {
  if (frame !== null) cancelAnimationFrame(frame);
  frame = null;
  playbackBar(canvas);
  const ctx = canvas.getContext("2d");
  const end = t[t.length - 1] || 0;
  let s = 0, k = 0, last = null;
  const show = () => {
    while (k + 1 < t.length && t[k + 1] <= s) k++;
    background();
    paths.forEach((p, i) => {
      const [x, y] = p[Math.min(k, p.length - 1)];
      ctx.fillStyle = colours[i % colours.length];
      ctx.beginPath(); ctx.arc(v.px(x), v.py(y), 6, 0, 2 * Math.PI); ctx.fill();
    });
    if (overlay) overlay(k);
    canvas.dataset.k = String(k);
  };
  const step = (now) => {
    if (last !== null) s = Math.min(s + ((now - last) / 1000) * speed * playback.rate, end);
    last = now;
    show();
    frame = playback.playing && s < end ? requestAnimationFrame(step) : null;
    if (frame === null) last = null;
  };
  // one recorded point on (by = 1), or back to the start (by = -Infinity)
  canvas.redraw = show;
  playback.draw = (by) => {
    if (by < 0) { s = 0; k = 0; } else if (k + 1 < t.length) { k += 1; s = t[k]; }
    show();
  };
  playback.replay = () => {
    if (frame === null && playback.playing) {
      if (s >= end) { s = 0; k = 0; }
      frame = requestAnimationFrame(step);
    }
  };
  if (playback.playing) frame = requestAnimationFrame(step);
  else show();
}

// The forces on a thrown ball as scenario tables: gravity `g` (m/s²), a
// horizontal constant `wind` force (N) when not zero, and a `drag` ("none",
// "linear", "quadratic") of coefficient `coef`; then the ground it lands on.
export function flightForces(s) {
  let t = `\n[[forces]]\nkind = "uniform_gravity"\nname = "gravity"\ng = [0.0, ${-s.g}]\n`;
  if (s.wind !== 0) t += `\n[[forces]]\nkind = "constant"\nname = "wind"\nforce = [${s.wind}, 0.0]\n`;
  if (s.drag !== "none") {
    const linear = s.drag === "linear";
    t += `\n[[forces]]\nkind = "${s.drag}_drag"\nname = "drag"\n${linear ? "b" : "c"} = "${s.coef} ${linear ? "kg/s" : "kg/m"}"\n`;
  }
  return t;
}

export function groundEvent(locate) {
  return `\n[[events]]\nname = "ground"\naxis = "y"\nvalue = 0.0\ndirection = "down"\nterminal = true\nlocate = "${locate}"\n`;
}
