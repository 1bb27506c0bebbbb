// The vectors page: superposition, work as a projection and torque as a cross
// product, with draggable arrow heads; the numbers are vecmech.vectors' own,
// from the server.
import { api, arrow, errorText, fmt, view } from "/static/explorer.js";

const $ = (id) => document.getElementById(id);
const canvas = $("canvas");
const v = view(canvas, -6, 6, -4.5, 4.5, 20);
const vecs = {
  F1: { xy: [3, 1], colour: "#c33" },
  F2: { xy: [-1, 2.5], colour: "#36c" },
  d: { xy: [4, -1], colour: "#393" },
  r: { xy: [-2, -2], colour: "#777" },
};
let reply = null;
let dragging = null;
let ticket = 0;

async function update() {
  const mine = ++ticket;
  const { status, data } = await api("/api/vectors", {
    forces: [vecs.F1.xy, vecs.F2.xy], displacement: vecs.d.xy, r: vecs.r.xy,
  });
  if (mine !== ticket) return;
  if (status !== 200) { $("error").textContent = errorText(data.error); return; }
  $("error").textContent = "";
  reply = data;
  const row = (k, val) => `<tr><th>${k}</th><td>${val}</td></tr>`;
  const pair = (p) => (p ? `(${fmt(p[0], 4)}, ${fmt(p[1], 4)})` : "–");
  $("numbers").innerHTML =
    row("F = F₁ + F₂ (N)", pair(data.net)) + row("|F| (N)", fmt(data.magnitude, 5)) +
    row("W₁ = F₁ · d (J)", fmt(data.work[0], 5)) + row("W₂ = F₂ · d (J)", fmt(data.work[1], 5)) +
    row("W = F · d (J)", fmt(data.net_work, 5)) +
    row("F along d (N)", fmt(data.component, 5)) + row("projection of F on d", pair(data.projection)) +
    row("τ₁, τ₂ = r × F (N m)", `${fmt(data.torque[0], 4)}, ${fmt(data.torque[1], 4)}`) +
    row("τ = r × F (N m)", fmt(data.net_torque, 5));
  $("numbers").dataset.vectors = JSON.stringify(Object.fromEntries(Object.entries(vecs).map(([k, o]) => [k, o.xy])));
  $("numbers").dataset.netWork = String(data.net_work);
  $("numbers").dataset.netTorque = String(data.net_torque);
  draw();
}

function draw() {
  const ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  ctx.strokeStyle = "#ddd"; ctx.lineWidth = 1;
  for (let x = -6; x <= 6; x++) { ctx.beginPath(); ctx.moveTo(v.px(x), v.py(-4.5)); ctx.lineTo(v.px(x), v.py(4.5)); ctx.stroke(); }
  for (let y = -4; y <= 4; y++) { ctx.beginPath(); ctx.moveTo(v.px(-6), v.py(y)); ctx.lineTo(v.px(6), v.py(y)); ctx.stroke(); }
  const [rx, ry] = vecs.r.xy;
  arrow(ctx, v, 0, 0, rx, ry, vecs.r.colour, v.s);
  arrow(ctx, v, 0, 0, ...vecs.d.xy, vecs.d.colour, v.s);
  arrow(ctx, v, rx, ry, ...vecs.F1.xy, vecs.F1.colour, v.s);
  arrow(ctx, v, rx, ry, ...vecs.F2.xy, vecs.F2.colour, v.s);
  if (reply) {
    arrow(ctx, v, rx, ry, ...reply.net, "#000", v.s);
    if (reply.projection) {
      ctx.setLineDash([5, 4]);
      arrow(ctx, v, 0, 0, ...reply.projection, "#000", v.s);
      ctx.setLineDash([]);
    }
  }
}

// The world point of an arrow's head.
function head(name) {
  const [x, y] = vecs[name].xy;
  if (name === "F1" || name === "F2") return [vecs.r.xy[0] + x, vecs.r.xy[1] + y];
  return [x, y];
}

function at(event) {
  const rect = canvas.getBoundingClientRect();
  const s = canvas.width / rect.width;
  return [v.wx((event.clientX - rect.left) * s), v.wy((event.clientY - rect.top) * s)];
}

canvas.addEventListener("pointerdown", (event) => {
  const [x, y] = at(event);
  let best = null, dist = 0.5;
  for (const name of Object.keys(vecs)) {
    const [hx, hy] = head(name);
    const dd = Math.hypot(hx - x, hy - y);
    if (dd < dist) { dist = dd; best = name; }
  }
  dragging = best;
});
canvas.addEventListener("pointermove", (event) => {
  if (!dragging) return;
  const [x, y] = at(event).map((c) => Math.round(c * 10) / 10);
  const base = dragging === "F1" || dragging === "F2" ? vecs.r.xy : [0, 0];
  vecs[dragging].xy = [x - base[0], y - base[1]];
  update();
});
window.addEventListener("pointerup", () => { dragging = null; });
update();
