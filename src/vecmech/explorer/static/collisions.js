// The collision lab: two to five balls with masses and sizes, on a line or a table,
// colliding with restitution e (down to 0, perfectly inelastic) at the exact times
// vecmech finds. Momentum vectors and their sum at the centre of mass; momentum
// and kinetic energy before and after; the contacts.
import { animate, arrow, axes, bounds, coalesced, fmt, polyline, runPage, scenarioLink, view } from "/static/explorer.js";

const $ = (id) => document.getElementById(id);
const NAMES = ["A", "B", "C", "D", "E"];
const COLOURS = ["#cc3333", "#3366cc", "#cc8800", "#339933", "#8844aa"];
const FIELDS = ["m", "r", "x", "y", "vx", "vy"];
// Each ball's start: mass, radius, position and velocity (a glancing shot in 2-D).
const START = [
  [1.0, 0.1, -1.0, 0.0, 1.0, 0.0],
  [1.0, 0.1, 0.0, 0.1, 0.0, 0.0],
  [2.0, 0.15, 0.6, -0.3, 0.0, 0.0],
  [0.5, 0.08, 1.0, 0.3, -0.5, 0.0],
  [1.0, 0.1, 1.5, 0.0, -1.0, 0.0],
];

const table = $("balls");
START.forEach((row, i) => {
  const tr = document.createElement("tr");
  tr.innerHTML = `<th style="color:${COLOURS[i]}">${NAMES[i]}</th>` + FIELDS.map((f, j) =>
    `<td><input type="number" id="${f}${i}" value="${row[j]}" step="${f === "m" ? 0.1 : 0.05}" size="4"></td>`).join("");
  table.appendChild(tr);
});

function settings() {
  const s = { dims: Number($("dims").value), count: Number($("count").value), e: Number($("e").value),
    duration: Number($("duration").value) };
  s.balls = [];
  for (let i = 0; i < s.count; i++) {
    const b = Object.fromEntries(FIELDS.map((f) => [f, Number($(`${f}${i}`).value)]));
    if (s.dims === 1) { b.y = 0; b.vy = 0; }
    s.balls.push(b);
  }
  return s;
}

export function scenarioText(s) {
  const dt = 0.01, every = Math.max(1, Math.ceil(s.duration / dt / 400));
  let t = `# Balls from the explorer's collision lab.
[simulation]
dimensions = 2
method = "verlet"
dt = "${dt} s"
t_end = "${s.duration} s"
record_every = ${every}
`;
  s.balls.forEach((b, i) => {
    t += `
[[particles]]
name = "${NAMES[i]}"
mass = "${b.m} kg"
radius = "${b.r} m"
position = [${b.x}, ${b.y}]
velocity = [${b.vx}, ${b.vy}]
`;
  });
  return t + `
[collisions]
restitution = ${s.e}
`;
}

const drawn = ["t", "x", "v", "kinetic", "momentum"];

async function update() {
  for (const k of ["e", "duration"]) $(k).nextElementSibling.textContent = $(k).value;
  const s = settings();
  table.querySelectorAll("tr").forEach((tr, i) => { if (i > 0) tr.style.display = i <= s.count ? "" : "none"; });
  for (const f of ["y", "vy"]) {
    for (let i = 0; i < 5; i++) $(`${f}${i}`).disabled = s.dims === 1;
  }
  const toml = scenarioText(s);
  const data = await runPage(toml, drawn);
  if (data === null) return;
  readouts(s, data);
  play(s, data.trajectory);
}

const vec = (p, digits = 4, scale = 0) => `(${fmt(p[0], digits, scale)}, ${fmt(p[1], digits, scale)})`;

function readouts(s, data) {
  const tr = data.trajectory, k = tr.t.length - 1;
  const pScale = Math.max(...s.balls.map((b) => b.m * Math.hypot(b.vx, b.vy)), 1e-300);
  $("p-before").textContent = vec(tr.momentum[0], 6, pScale);
  $("p-after").textContent = vec(tr.momentum[k], 6, pScale);
  $("ke-before").textContent = fmt(tr.kinetic[0], 6);
  $("ke-after").textContent = fmt(tr.kinetic[k], 6, tr.kinetic[0]);
  $("ke-after").dataset.value = String(tr.kinetic[k]);
  const lost = -(data.summary.collision_work ?? 0);
  $("ke-lost").textContent = fmt(lost, 6, tr.kinetic[0]);
  $("ke-lost").dataset.value = String(lost);
  const after = $("after");
  while (after.rows.length > 1) after.deleteRow(1);
  s.balls.forEach((b, i) => {
    const row = after.insertRow();
    const v = tr.v[k][i];
    row.innerHTML = `<th style="color:${COLOURS[i]}">${NAMES[i]}</th><td>${vec(v, 4, pScale / b.m)}</td><td>${vec([b.m * v[0], b.m * v[1]], 4, pScale)}</td>`;
    row.dataset.vx = String(v[0]);
  });
  const list = $("contacts");
  list.innerHTML = "";
  const contacts = Array.isArray(data.summary.collisions) ? data.summary.collisions : [];
  for (const c of contacts.slice(0, 20)) {
    const li = document.createElement("li");
    li.textContent = `${c.first} and ${c.second} at t = ${fmt(c.t, 12)} s, impulse ${fmt(c.impulse, 6)} N·s`;
    li.dataset.t = String(c.t);
    list.appendChild(li);
  }
  if (contacts.length === 0) list.innerHTML = "<li>none</li>";
}

function play(s, tr) {
  const canvas = $("canvas"), ctx = canvas.getContext("2d");
  const n = s.count;
  const paths = [];
  for (let i = 0; i < n; i++) paths.push(tr.x.map((row) => row[i]));
  const pad = Math.max(...s.balls.map((b) => b.r)) + 0.2;
  const [x0, x1, y0, y1] = bounds(paths, 0);
  const lo = Math.min(y0, ...paths.flat().map((p) => p[1]));
  const v = view(canvas, x0 - pad, x1 + pad, Math.min(lo, 0) - pad, Math.max(y1, 0) + pad);
  const M = s.balls.reduce((a, b) => a + b.m, 0);
  const pScale = Math.max(...s.balls.map((b) => b.m * Math.hypot(b.vx, b.vy)), 1e-9);
  const scale = (0.5 * v.s) / pScale; // the largest starting momentum: half a metre
  const background = () => {
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    axes(ctx, v, canvas);
    for (let i = 0; i < n; i++) polyline(ctx, v, paths[i], COLOURS[i] + "55", 1.5);
  };
  const overlay = (k) => {
    let cx = 0, cy = 0;
    for (let i = 0; i < n; i++) {
      const [x, y] = tr.x[k][i], [vx, vy] = tr.v[k][i], b = s.balls[i];
      cx += (b.m * x) / M; cy += (b.m * y) / M;
      ctx.fillStyle = COLOURS[i] + "cc";
      ctx.beginPath(); ctx.arc(v.px(x), v.py(y), b.r * v.s, 0, 2 * Math.PI); ctx.fill();
      if (Math.hypot(vx, vy) > 0) arrow(ctx, v, x, y, b.m * vx, b.m * vy, "#2a2", scale, "p");
      ctx.fillStyle = "#fff"; ctx.font = "bold 12px sans-serif"; ctx.fillText(NAMES[i], v.px(x) - 4, v.py(y) + 4);
    }
    const [px, py] = tr.momentum[k];
    if (Math.hypot(px, py) > 0) arrow(ctx, v, cx, cy, px, py, "#000", scale, "Σp");
    ctx.strokeStyle = "#000"; ctx.lineWidth = 2;
    const X = v.px(cx), Y = v.py(cy);
    ctx.beginPath(); ctx.moveTo(X - 6, Y - 6); ctx.lineTo(X + 6, Y + 6); ctx.moveTo(X - 6, Y + 6); ctx.lineTo(X + 6, Y - 6); ctx.stroke();
    ctx.fillStyle = "#444"; ctx.font = "14px sans-serif"; ctx.fillText(`t = ${fmt(tr.t[k], 4)} s`, 10, 20);
  };
  animate(canvas, v, tr.t, [], background, [], 1, overlay);
}

const refresh = coalesced(update);
for (const k of ["dims", "count", "e", "duration"]) $(k).addEventListener("input", refresh);
table.addEventListener("change", refresh);
$("as-scenario").addEventListener("click", () => { window.location.href = scenarioLink(scenarioText(settings())); });
refresh();
