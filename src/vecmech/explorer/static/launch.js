// The launch-angle page: range against angle for the current settings (a sweep
// run on the server), the best angle refined past the grid, and the closed form
// of the drag-free range beside it.
import { coalesced, api, errorText, flightForces, fmt, groundEvent, scenarioLink } from "/static/explorer.js";

const $ = (id) => document.getElementById(id);
const ids = ["speed", "height", "wind", "coef", "g"];
const PARAM = "particles.ball.angle";

function settings() {
  const s = Object.fromEntries(ids.map((k) => [k, Number($(k).value)]));
  s.drag = $("drag").value;
  return s;
}

export function scenarioText(s) {
  const t = `# One launch from the explorer's launch-angle page; sweep particles.ball.angle.
[simulation]
dimensions = 2
method = "verlet"
dt = "0.01 s"
max_steps = 20000
record = "ends"

[[particles]]
name = "ball"
mass = "1 kg"
position = [0.0, ${s.height}]
speed = "${s.speed} m/s"
angle = "45 deg"
`;
  return t + flightForces(s) + groundEvent("exact");
}

// The drag-free range from height h, R = v cos(a) (v sin(a) + sqrt(v² sin²(a) + 2 g h)) / g,
// largest at sin(a) = 1 / sqrt(2 + 2 g h / v²): the textbook's check on the sweep.
function closedForm(s) {
  const a = Math.asin(1 / Math.sqrt(2 + (2 * s.g * s.height) / (s.speed * s.speed)));
  const vs = s.speed * Math.sin(a);
  return [(a * 180) / Math.PI, (s.speed * Math.cos(a) * (vs + Math.sqrt(vs * vs + 2 * s.g * s.height))) / s.g];
}

async function update() {
  for (const k of ids) $(k).nextElementSibling.textContent = $(k).value;
  const s = settings();
  const toml = scenarioText(s);
  $("toml").textContent = toml;
  const { status, data } = await api("/api/sweep", {
    scenario: toml, parameters: { [PARAM]: "1deg:89deg:45" }, maximize: "range",
  });
  if (status !== 200) { $("error").textContent = errorText(data.error); return; }
  $("error").textContent = "";
  const ia = data.columns.indexOf(PARAM), ir = data.columns.indexOf("range");
  const points = data.rows.map((r) => [r[ia], r[ir]]);
  const best = data.optimum;
  const ba = $("best-angle");
  ba.textContent = fmt(best.params[PARAM], 7);
  ba.dataset.value = String(best.params[PARAM]);
  $("best-range").textContent = fmt(best.value, 7);
  $("grid-angle").textContent = fmt(best.grid_best[PARAM], 4);
  const [ca, cr] = closedForm(s);
  $("closed-angle").textContent = fmt(ca, 7);
  $("closed-range").textContent = fmt(cr, 7);
  draw(points, best, s);
}

function draw(points, best, s) {
  const canvas = $("canvas"), ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const pad = 40, w = canvas.width - 2 * pad, h = canvas.height - 2 * pad;
  const top = Math.max(...points.map((p) => p[1]), 1e-9) * 1.1;
  const px = (a) => pad + (a / 90) * w, py = (r) => canvas.height - pad - (r / top) * h;
  ctx.strokeStyle = "#888"; ctx.strokeRect(pad, pad, w, h);
  ctx.fillStyle = "#444"; ctx.font = "12px sans-serif";
  for (let a = 0; a <= 90; a += 15) ctx.fillText(`${a}°`, px(a) - 8, canvas.height - pad + 16);
  ctx.fillText("range (m)", 4, pad - 8);
  ctx.strokeStyle = "#c33"; ctx.lineWidth = 2; ctx.beginPath();
  points.forEach(([a, r], i) => (i ? ctx.lineTo(px(a), py(r)) : ctx.moveTo(px(a), py(r))));
  ctx.stroke();
  ctx.fillStyle = "#070"; ctx.beginPath();
  ctx.arc(px(best.params[PARAM]), py(best.value), 5, 0, 2 * Math.PI); ctx.fill();
  ctx.strokeStyle = "#36c"; ctx.setLineDash([4, 4]); ctx.beginPath();
  ctx.moveTo(px(45), pad); ctx.lineTo(px(45), canvas.height - pad); ctx.stroke(); ctx.setLineDash([]);
}

const refresh = coalesced(update);
for (const k of [...ids, "drag"]) $(k).addEventListener("input", refresh);
$("as-scenario").addEventListener("click", () => { window.location.href = scenarioLink(scenarioText(settings())); });
refresh();
