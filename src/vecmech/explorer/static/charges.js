// The charges page: two to four point charges under their Coulomb force (the
// vecmech pair law with the charges as weights), placed by dragging; their paths,
// the force on each from the run's own free-body forces, the field of the charges
// as arrows (the pair law's own, from the server), and the momentum and energy the
// run keeps.
import { animate, arrow, axes, coalesced, fmt, polyline, runPage, scenarioLink, view } from "/static/explorer.js";

const $ = (id) => document.getElementById(id);
const ids = ["qA", "qB", "qC", "qD", "mass", "soft", "duration", "dt"];
const NAMES = ["A", "B", "C", "D"];
const K = 8.9875517923e9;
// Where each charge starts (m), moved by dragging.
const start = [[-0.3, 0.0], [0.3, 0.0], [0.0, 0.4], [0.0, -0.4]];
const WORLD = [-1, 1, -0.7, 0.7];

function settings() {
  const s = Object.fromEntries(ids.map((k) => [k, Number($(k).value)]));
  s.count = Number($("count").value);
  s.method = $("method").value;
  s.start = start.slice(0, s.count).map((p) => [...p]);
  return s;
}

export function scenarioText(s) {
  const every = Math.max(1, Math.ceil(s.duration / s.dt / 1500));
  let t = `# Point charges from the explorer's charges page.
[simulation]
dimensions = 2
method = "${s.method}"
dt = "${s.dt} s"
t_end = "${s.duration} s"
record_every = ${every}
`;
  for (let i = 0; i < s.count; i++) {
    t += `
[[particles]]
name = "${NAMES[i]}"
mass = "${s.mass} g"
charge = "${s[`q${NAMES[i]}`]} uC"
position = [${s.start[i][0]}, ${s.start[i][1]}]
velocity = [0.0, 0.0]
`;
  }
  return t + `
[[forces]]
kind = "coulomb"
name = "coulomb"
softening = "${s.soft} cm"
`;
}

// The page's closed form for the start: k qA qB / (r² + ε²) times r / sqrt(r² + ε²).
export function startForce(s) {
  const [a, b] = [s.start[0], s.start[1]];
  const r2 = (b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2, eps2 = (s.soft / 100) ** 2;
  return (K * s.qA * 1e-6 * s.qB * 1e-6 * Math.sqrt(r2)) / (r2 + eps2) ** 1.5;
}

const drawn = ["t", "x", "momentum", "forces"];
// The points of the field's arrows: a grid over the picture (m), every 0.125 m.
const GRID = [];
for (let x = -0.9375; x < 1; x += 0.125) for (let y = -0.625; y < 0.7; y += 0.125) GRID.push([x, y]);
const FIELD_RECORDS = 40; // the recorded times at which the server sends the field
let last = null;

async function update() {
  for (const k of ids) $(k).nextElementSibling.textContent = $(k).value;
  for (let i = 0; i < 4; i++) {
    $(`q${NAMES[i]}`).parentElement.style.display = i < Number($("count").value) ? "" : "none";
  }
  const s = settings();
  const toml = scenarioText(s);
  const data = await runPage(toml, drawn, { points: GRID, records: FIELD_RECORDS });
  if (data === null) return;
  readouts(s, data);
  last = { s, tr: data.trajectory };
  canvas.shown = data.trajectory; // (what the picture draws, for a test to read)
  play(s, data.trajectory);
}

function readouts(s, data) {
  const F = data.trajectory.forces.coulomb;
  const ab = F ? Math.hypot(...F[0][0]) : 0; // (on A at the start: B's and the others' pull)
  const shown = s.count === 2 ? ab : null;
  $("force-ab").textContent = shown === null ? "(with 2 charges)" : fmt(shown, 10);
  $("force-ab").dataset.value = shown === null ? "" : String(shown);
  $("force-ab-exact").textContent = fmt(Math.abs(startForce(s)), 10);
  $("force-ab-exact").dataset.value = String(Math.abs(startForce(s)));
  const p = data.trajectory.momentum, k = p.length - 1;
  $("dp").textContent = fmt(Math.hypot(p[k][0] - p[0][0], p[k][1] - p[0][1]), 3);
  const err = data.summary.energy.numerical_error;
  $("energy-error").textContent = fmt(err.final, 3, err.scale);
}

function play(s, tr) {
  const canvas = $("canvas"), ctx = canvas.getContext("2d");
  const v = view(canvas, ...WORLD);
  const n = s.count;
  const paths = [];
  for (let i = 0; i < n; i++) paths.push(tr.x.map((row) => row[i]));
  const F = tr.forces.coulomb || tr.x.map(() => Array(n).fill([0, 0]));
  const Fmax = Math.max(...F[0].map((f) => Math.hypot(...f)), 1e-300);
  const colour = (i) => (s[`q${NAMES[i]}`] >= 0 ? "#cc3333" : "#3366cc");
  const background = () => {
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    axes(ctx, v, canvas);
    for (let i = 0; i < n; i++) polyline(ctx, v, paths[i], colour(i) + "88", 1.5);
  };
  const overlay = (k) => {
    if ($("show-field").checked) field(ctx, v, tr.field, k);
    for (let i = 0; i < n; i++) {
      const [x, y] = tr.x[k][i];
      const [fx, fy] = F[k][i];
      // to the start's scale, an arrow at most 0.3 m long (a close pass is far stronger)
      const size = Math.hypot(fx, fy), scale = (0.25 * v.s) / Fmax;
      if (size > 0) arrow(ctx, v, x, y, fx, fy, "#2a2", Math.min(scale, (0.3 * v.s) / size), "F");
      ctx.fillStyle = colour(i); ctx.beginPath(); ctx.arc(v.px(x), v.py(y), 9, 0, 2 * Math.PI); ctx.fill();
      ctx.fillStyle = "#fff"; ctx.font = "bold 11px sans-serif"; ctx.fillText(NAMES[i], v.px(x) - 4, v.py(y) + 4);
    }
    ctx.fillStyle = "#444"; ctx.font = "14px sans-serif"; ctx.fillText(`t = ${fmt(tr.t[k], 4)} s`, 10, 20);
  };
  animate(canvas, v, tr.t, [], background, [], 1, overlay);
}

// The electric field of the charges where they are at record k (the server's, at
// the nearest of its recorded times at or before k): at each grid point an arrow
// of one length along E, darker where |E| is stronger (a decade a shade).
function field(ctx, v, f, k) {
  let r = 0;
  while (r + 1 < f.index.length && f.index[r + 1] <= k) r++;
  const E = f.values.coulomb[r];
  const logs = E.map((e) => (e[0] === null ? -Infinity : Math.log10(Math.hypot(...e) + 1e-300)));
  const top = Math.max(...logs);
  ctx.save(); ctx.strokeStyle = "#000"; ctx.lineWidth = 1.2;
  GRID.forEach(([x, y], j) => {
    if (!Number.isFinite(logs[j])) return;
    const size = Math.hypot(...E[j]), ux = E[j][0] / size, uy = E[j][1] / size, half = 0.045;
    ctx.globalAlpha = Math.max(0.08, 1 - 0.25 * (top - logs[j]));
    const ax = v.px(x - half * ux), ay = v.py(y - half * uy), bx = v.px(x + half * ux), by = v.py(y + half * uy);
    ctx.beginPath(); ctx.moveTo(ax, ay); ctx.lineTo(bx, by);
    const a = Math.atan2(by - ay, bx - ax);
    ctx.lineTo(bx - 5 * Math.cos(a - 0.5), by - 5 * Math.sin(a - 0.5));
    ctx.moveTo(bx, by); ctx.lineTo(bx - 5 * Math.cos(a + 0.5), by - 5 * Math.sin(a + 0.5));
    ctx.stroke();
  });
  ctx.restore();
  ctx.canvas.dataset.fieldRecord = String(f.index[r]);
}

// Dragging a charge moves where it starts (the run is asked again on release).
const canvas = $("canvas");
let dragging = -1;
function world(event) {
  const box = canvas.getBoundingClientRect(), v = view(canvas, ...WORLD);
  const px = ((event.clientX - box.left) * canvas.width) / box.width;
  const py = ((event.clientY - box.top) * canvas.height) / box.height;
  return [v.wx(px), v.wy(py)];
}
canvas.addEventListener("pointerdown", (event) => {
  const [x, y] = world(event);
  const n = Number($("count").value);
  let best = -1, near = 0.08;
  for (let i = 0; i < n; i++) {
    const d = Math.hypot(start[i][0] - x, start[i][1] - y);
    if (d < near) { best = i; near = d; }
  }
  dragging = best;
});
canvas.addEventListener("pointermove", (event) => {
  if (dragging < 0) return;
  const [x, y] = world(event);
  start[dragging] = [Math.round(x * 1000) / 1000, Math.round(y * 1000) / 1000];
});
window.addEventListener("pointerup", () => {
  if (dragging >= 0) { dragging = -1; refresh(); }
});

const refresh = coalesced(update);
for (const k of [...ids, "count", "method"]) $(k).addEventListener("input", refresh);
$("show-field").addEventListener("input", () => { if (canvas.redraw) canvas.redraw(); });
$("as-scenario").addEventListener("click", () => { window.location.href = scenarioLink(scenarioText(settings())); });
refresh();
