// The projectile page: the controls make a scenario, the server runs it, the
// canvas draws it (the last ten paths kept for comparison).
import {
  coalesced, energyBars,
  animate, api, arrow, axes, bounds, errorText, flightForces, fmt, groundEvent, paths, polyline, scenarioLink, view,
} from "/static/explorer.js";

const $ = (id) => document.getElementById(id);
const ids = ["speed", "angle", "height", "mass", "wind", "coef", "g", "dt"];
const kept = [];
let latest = null;

function settings() {
  const s = Object.fromEntries(ids.map((k) => [k, Number($(k).value)]));
  s.drag = $("drag").value;
  s.method = $("method").value;
  return s;
}

// The scenario file of the current settings: what `vecmech run` runs.
export function scenarioText(s) {
  const a = (s.angle * Math.PI) / 180;
  const vx = s.speed * Math.cos(a), vy = s.speed * Math.sin(a);
  const disc = vy * vy + 2 * s.g * s.height;
  const flight = (vy + Math.sqrt(Math.max(disc, 0))) / s.g + s.dt;
  const steps = Math.ceil(flight / s.dt) + 10;
  const every = Math.max(1, Math.ceil(steps / 1500));
  const exact = s.method === "exact";
  const t = `# A projectile from the explorer's projectile page.
[simulation]
dimensions = 2
method = "${exact ? "verlet" : "euler-cromer"}"
dt = "${s.dt} s"
max_steps = ${Math.max(steps * 2, 100)}
record_every = ${every}

[[particles]]
name = "ball"
mass = "${s.mass} kg"
position = [0.0, ${s.height}]
velocity = [${vx}, ${vy}]
`;
  return t + flightForces(s) + groundEvent(exact ? "exact" : "step");
}

function showOutputs() {
  for (const k of ids) $(k).nextElementSibling.textContent = $(k).value;
}

async function update() {
  showOutputs();
  const asked = settings(); // (the controls may move while the answer is on its way)
  const toml = scenarioText(asked);
  $("toml").textContent = toml;
  const { status, data } = await api("/api/run", { scenario: toml });
  if (status !== 200) {
    $("error").textContent = errorText(data.error);
    return;
  }
  $("error").textContent = "";
  latest = { toml, summary: data.summary, trajectory: data.trajectory, settings: asked };
  kept.push(latest);
  if (kept.length > 10) kept.shift();
  readouts();
  draw();
  // the ball flies along its path in real time
  animate($("canvas"), latest.view, latest.trajectory.t, [paths(latest.trajectory)[0]], () => draw(), ["#c33"]);
}

function readouts() {
  const s = latest.summary;
  const landing = Array.isArray(s.events) && s.events.length ? s.events[0] : null;
  const lx = $("landing-x");
  lx.textContent = landing ? fmt(landing.position[0], 6) : "–";
  lx.dataset.value = landing ? String(landing.position[0]) : "";
  $("landing-t").textContent = landing ? fmt(landing.t, 6) : "–";
  const xs = latest.trajectory.x.map((r) => r[0]);
  let k = 0;
  xs.forEach((p, j) => { if (p[1] > xs[k][1]) k = j; });
  $("apex-y").textContent = fmt(xs[k][1], 5);
  $("apex-x").textContent = fmt(xs[k][0], 5);
  const scale = s.energy.numerical_error.scale;
  const rows = Object.entries(s.work).map(([name, w]) => `<tr><th>work by ${name}</th><td>${fmt(w, 6, scale)} J</td></tr>`);
  const dke = s.energy.kinetic.final - s.energy.kinetic.initial;
  rows.push(`<tr><th>ΔKE</th><td>${fmt(dke, 6, scale)} J</td></tr>`);
  rows.push(`<tr><th>residual (the method's error)</th><td>${fmt(s.work_residual, 3, scale)} J</td></tr>`);
  $("ledger").innerHTML = rows.join("");
  bars(latest.trajectory.kinetic.length - 1);
}

function bars(j) {
  const tr = latest.trajectory;
  const low = Math.min(...tr.potential);
  const top = Math.max(1e-12, ...tr.kinetic.map((k, i) => k + tr.potential[i] - low));
  energyBars($("bars"), tr.kinetic[j], tr.potential[j] - low, top);
}

function draw(probe = null) {
  const canvas = $("canvas");
  const ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const all = kept.map((r) => paths(r.trajectory)[0]);
  const [x0, x1, y0, y1] = bounds(all);
  const v = view(canvas, x0, x1, Math.min(y0, 0), y1);
  axes(ctx, v, canvas);
  ctx.strokeStyle = "#888"; ctx.beginPath(); ctx.moveTo(0, v.py(0)); ctx.lineTo(canvas.width, v.py(0)); ctx.stroke();
  all.forEach((p, i) => polyline(ctx, v, p, i === all.length - 1 ? "#c33" : "rgba(60,60,160,0.35)", i === all.length - 1 ? 2.5 : 1.5));
  if (!latest) return;
  const tr = latest.trajectory;
  const j = probe === null ? 0 : probe;
  const [x, y] = tr.x[j][0], [vx, vy] = tr.v[j][0];
  arrow(ctx, v, x, y, vx, vy, "#c33", 4);
  const s = latest.settings;
  arrow(ctx, v, x, y, s.wind / s.mass, -s.g, "#36c", 4);
  const xs = tr.x.map((row) => row[0]);
  const apex = xs.reduce((a, p) => (p[1] > a[1] ? p : a), xs[0]);
  ctx.fillStyle = "#36c";
  ctx.beginPath(); ctx.arc(v.px(apex[0]), v.py(apex[1]), 5, 0, 2 * Math.PI); ctx.fill();
  ctx.font = "12px sans-serif";
  ctx.fillText(`apex ${fmt(apex[1], 4)} m`, v.px(apex[0]) + 8, v.py(apex[1]) - 8);
  const landing = latest.summary.events && latest.summary.events[0];
  if (landing) {
    ctx.fillStyle = "#070";
    ctx.beginPath(); ctx.arc(v.px(landing.position[0]), v.py(landing.position[1]), 5, 0, 2 * Math.PI); ctx.fill();
    ctx.fillText(`landing ${fmt(landing.position[0], 5)} m`, v.px(landing.position[0]) - 120, v.py(landing.position[1]) - 10);
  }
  latest.view = v;
}

function probeAt(event) {
  if (!latest || !latest.view) return;
  const r = $("canvas").getBoundingClientRect();
  const scale = $("canvas").width / r.width;
  const px = (event.clientX - r.left) * scale, py = (event.clientY - r.top) * scale;
  const v = latest.view, tr = latest.trajectory;
  let best = 0, dist = Infinity;
  tr.x.forEach((row, j) => {
    const d = Math.hypot(v.px(row[0][0]) - px, v.py(row[0][1]) - py);
    if (d < dist) { dist = d; best = j; }
  });
  if (dist > 20) return;
  const [x, y] = tr.x[best][0], [vx, vy] = tr.v[best][0];
  $("probe").textContent = `t = ${fmt(tr.t[best], 5)} s, x = (${fmt(x, 5)}, ${fmt(y, 5)}) m, v = (${fmt(vx, 5)}, ${fmt(vy, 5)}) m/s`;
  bars(best);
  draw(best);
}

const refresh = coalesced(update);
for (const k of [...ids, "drag", "method"]) $(k).addEventListener("input", refresh);
$("clear").addEventListener("click", () => { kept.length = 0; if (latest) kept.push(latest); draw(); });
$("as-scenario").addEventListener("click", () => { window.location.href = scenarioLink(scenarioText(settings())); });
$("canvas").addEventListener("mousemove", probeAt);
refresh();
