// The pendulum page: a bob on a rigid rod (a vecmech rod, held by SHAKE and
// RATTLE); its period measured by the events of its crossings of the vertical,
// beside the small-angle and the exact period; the rod's tension drawn on the bob.
import { animate, arrow, axes, coalesced, energyBars, fmt, runPage, scenarioLink, view } from "/static/explorer.js";

const $ = (id) => document.getElementById(id);
const ids = ["amplitude", "length", "mass", "g", "dt", "periods"];

function settings() {
  const s = Object.fromEntries(ids.map((k) => [k, Number($(k).value)]));
  s.method = $("method").value;
  s.link = $("link").value;
  return s;
}

// The complete elliptic integral of the first kind, K(m) (parameter m = k²), by the
// arithmetic-geometric mean: K = π / (2 AGM(1, √(1 - m))).
export function ellipticK(m) {
  let a = 1, b = Math.sqrt(1 - m);
  for (let i = 0; i < 40 && Math.abs(a - b) > 1e-16 * a; i++) [a, b] = [(a + b) / 2, Math.sqrt(a * b)];
  return Math.PI / (2 * a);
}

export function exactPeriod(s) {
  const a = (s.amplitude * Math.PI) / 180;
  return 4 * Math.sqrt(s.length / s.g) * ellipticK(Math.sin(a / 2) ** 2);
}

// The run: released from rest at the amplitude, long enough for `periods` full
// periods between crossings of the vertical (the first comes a quarter in).
export function scenarioText(s) {
  const a = (s.amplitude * Math.PI) / 180;
  const tEnd = (s.periods + 0.5) * exactPeriod(s);
  const every = Math.max(1, Math.ceil(tEnd / s.dt / 2000));
  return `# A pendulum from the explorer's pendulum page: ${s.amplitude} deg on a ${s.length} m ${s.link}.
[simulation]
dimensions = 2
method = "${s.method}"
dt = "${s.dt} s"
t_end = "${tEnd} s"
record_every = ${every}

[[particles]]
name = "bob"
mass = "${s.mass} kg"
position = [${s.length * Math.sin(a)}, ${-s.length * Math.cos(a)}]
velocity = [0.0, 0.0]

[[forces]]
kind = "uniform_gravity"
name = "gravity"
g = [0.0, ${-s.g}]

[[constraints]]
kind = "${s.link}"
name = "${s.link}"
particle = "bob"
anchor = [0.0, 0.0]
length = "${s.length} m"

[[events]]
name = "vertical"
axis = "x"
value = 0.0
direction = "both"
`;
}

const drawn = ["t", "x", "kinetic", "potential", "tension"];

async function update() {
  for (const k of ids) $(k).nextElementSibling.textContent = $(k).value;
  const s = settings();
  const toml = scenarioText(s);
  const data = await runPage(toml, drawn);
  if (data === null) return;
  readouts(s, data.summary);
  play(s, data.trajectory);
}

function readouts(s, summary) {
  const t = summary.events.filter((e) => e.name === "vertical").map((e) => e.t);
  const changes = summary.events.filter((e) => e.name === s.link);
  $("transitions").textContent = changes.length
    ? changes.map((e) => `${e.direction} at ${fmt(e.t, 6)} s`).join(", ") : "none";
  const measured = t.length >= 3 ? t[2] - t[0] : null;
  const exact = exactPeriod(s);
  show("period", measured, 10);
  show("exact", exact, 10);
  show("small", 2 * Math.PI * Math.sqrt(s.length / s.g), 10);
  $("period-error").textContent = measured === null ? "–" : fmt((measured - exact) / exact, 3);
  const a = (s.amplitude * Math.PI) / 180;
  const closed = s.mass * s.g * (3 - 2 * Math.cos(a));
  $("bottom").textContent = `${fmt(closed, 6)} (a rod's: m g (3 - 2 cos a)); largest recorded ${fmt(summary.tension[s.link].max, 6)}`;
  const scale = summary.energy.numerical_error.scale;
  $("rod-work").textContent = fmt(summary.work[s.link], 3, scale);
}

function show(id, value, digits) {
  $(id).textContent = value === null ? "–" : fmt(value, digits);
  $(id).dataset.value = value === null ? "" : String(value);
}

// The bob swinging in real time: the rod or string (dashed while slack), the
// tension on the bob (towards the anchor, to a scale of the largest), the energy bars.
function play(s, tr) {
  const canvas = $("canvas"), ctx = canvas.getContext("2d");
  const L = s.length, v = view(canvas, -1.15 * L, 1.15 * L, -1.15 * L, 1.15 * L);
  const Tmax = Math.max(...tr.tension.map((row) => Math.abs(row[0])), 1e-12);
  const Emin = Math.min(...tr.potential), top = Math.max(...tr.kinetic) + 1e-12;
  const background = () => {
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    axes(ctx, v, canvas);
    ctx.strokeStyle = "#bbb"; ctx.lineWidth = 1; ctx.beginPath();
    ctx.arc(v.px(0), v.py(0), L * v.s, 0, 2 * Math.PI); ctx.stroke();
  };
  const overlay = (k) => {
    const [x, y] = tr.x[k][0], T = tr.tension[k][0];
    ctx.strokeStyle = "#333"; ctx.lineWidth = 3; ctx.setLineDash(T === 0 ? [6, 6] : []);
    ctx.beginPath(); ctx.moveTo(v.px(0), v.py(0)); ctx.lineTo(v.px(x), v.py(y)); ctx.stroke();
    ctx.setLineDash([]);
    arrow(ctx, v, x, y, (-x / L) * T, (-y / L) * T, "#c33", (0.5 * L * v.s) / Tmax, "T");
    ctx.fillStyle = "#36c"; ctx.beginPath(); ctx.arc(v.px(x), v.py(y), 10, 0, 2 * Math.PI); ctx.fill();
    ctx.fillStyle = "#c33"; ctx.font = "14px sans-serif";
    ctx.fillText(`tension ${fmt(T, 4)} N`, 10, 20);
    ctx.fillStyle = "#444"; ctx.fillText(`t = ${fmt(tr.t[k], 4)} s`, 10, 40);
    energyBars($("bars"), tr.kinetic[k], tr.potential[k] - Emin, top);
  };
  animate(canvas, v, tr.t, [], background, [], 1, overlay);
}

const refresh = coalesced(update);
for (const k of [...ids, "method", "link"]) $(k).addEventListener("input", refresh);
$("as-scenario").addEventListener("click", () => { window.location.href = scenarioLink(scenarioText(settings())); });
refresh();
