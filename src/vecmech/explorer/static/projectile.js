// The projectile page: the controls make a scenario, the server runs it, the
// canvas draws it. A shot fired at the target stays drawn (the last ten), with
// whether it hit; the other method (the chapter's Euler-Cromer beside the exact
// landing) can be drawn beside it.
import {
  coalesced, energyBars,
  animate, api, arrow, axes, bounds, errorText, flightForces, fmt, groundEvent, paths, polyline, scenarioLink, view,
} from "/static/explorer.js";

const $ = (id) => document.getElementById(id);
const ids = ["speed", "angle", "height", "mass", "wind", "coef", "g", "dt", "target"];
const kept = []; // the fired shots
let latest = null, other = null;
const TARGET_WIDTH = 1.0; // m
// the run's arrays the page draws: its forces are the run's own free-body forces
const DRAWN = ["t", "x", "v", "kinetic", "potential", "work", "forces"];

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
  const { status, data } = await api("/api/run", { scenario: toml, fields: DRAWN });
  if (status !== 200) {
    $("error").textContent = errorText(data.error);
    return;
  }
  $("error").textContent = "";
  latest = { toml, summary: data.summary, trajectory: data.trajectory, settings: asked };
  other = $("compare").checked ? await otherMethod(asked) : null;
  readouts();
  draw();
  // the ball flies along its path in real time, with its velocity and its forces
  animate($("canvas"), latest.view, latest.trajectory.t, [paths(latest.trajectory)[0]], scene, ["#c33"], 1,
    (k) => { vectors(latest.view, k); bars(k); });
}

// The same shot by the other method (the chapter's Euler-Cromer with its stop rule,
// or Verlet with the exact landing).
async function otherMethod(asked) {
  const s = { ...asked, method: asked.method === "exact" ? "chapter" : "exact" };
  const { status, data } = await api("/api/run", { scenario: scenarioText(s), fields: ["t", "x"] });
  return status === 200 ? { summary: data.summary, trajectory: data.trajectory } : null;
}

const landingOf = (run) => (run && Array.isArray(run.summary.events) && run.summary.events.length
  ? run.summary.events[0] : null);

// Fire: the shot stays drawn, and the page says whether it hit the target.
function fire() {
  if (!latest) return;
  kept.push(latest);
  if (kept.length > 10) kept.shift();
  const landing = landingOf(latest), hit = $("hit");
  if (!landing) { hit.textContent = "no landing: the shot never comes down"; return; }
  const miss = landing.position[0] - Number($("target").value);
  hit.dataset.miss = String(miss);
  hit.textContent = Math.abs(miss) <= TARGET_WIDTH / 2
    ? `Hit! ${fmt(Math.abs(miss), 3)} m from the centre`
    : `${miss < 0 ? "Short" : "Long"} by ${fmt(Math.abs(miss), 3)} m`;
  hit.className = Math.abs(miss) <= TARGET_WIDTH / 2 ? "readout hit" : "readout";
  draw();
}

function readouts() {
  const o = landingOf(other);
  $("other").hidden = other === null;
  $("other-x").textContent = o ? fmt(o.position[0], 6) : "–";
  $("other-x").dataset.value = o ? String(o.position[0]) : "";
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

// The picture without the ball's vectors: the paths, the target, the apex and the
// landing; its view is kept in `latest.view`.
function scene() {
  const canvas = $("canvas");
  const ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const fired = kept.map((r) => paths(r.trajectory)[0]);
  const now = latest ? paths(latest.trajectory)[0] : [];
  const beside = other ? paths(other.trajectory)[0] : [];
  const target = Number($("target").value);
  const [x0, x1, y0, y1] = bounds([...fired, now, beside, [[target + TARGET_WIDTH, 0]]]);
  const v = view(canvas, x0, x1, Math.min(y0, 0), y1);
  axes(ctx, v, canvas);
  ctx.strokeStyle = "#888"; ctx.beginPath(); ctx.moveTo(0, v.py(0)); ctx.lineTo(canvas.width, v.py(0)); ctx.stroke();
  // the target: a 1 m board on the ground, striped
  for (let k = 0; k < 4; k++) {
    ctx.fillStyle = k % 2 ? "#fff" : "#d22";
    const a = target - TARGET_WIDTH / 2 + (k * TARGET_WIDTH) / 4;
    ctx.fillRect(v.px(a), v.py(0) - 4, (TARGET_WIDTH / 4) * v.s, 8);
  }
  fired.forEach((p) => polyline(ctx, v, p, "rgba(60,60,160,0.35)", 1.5));
  if (beside.length) {
    ctx.save(); ctx.setLineDash([6, 4]); polyline(ctx, v, beside, "#2a2", 2); ctx.restore();
  }
  polyline(ctx, v, now, "#c33", 2.5);
  if (latest) {
    latest.view = v;
    marks(ctx, v);
  }
  return v;
}

function marks(ctx, v) {
  const xs = latest.trajectory.x.map((row) => row[0]);
  const apex = xs.reduce((a, p) => (p[1] > a[1] ? p : a), xs[0]);
  ctx.fillStyle = "#36c";
  ctx.beginPath(); ctx.arc(v.px(apex[0]), v.py(apex[1]), 5, 0, 2 * Math.PI); ctx.fill();
  ctx.font = "12px sans-serif";
  ctx.fillText(`apex ${fmt(apex[1], 4)} m`, v.px(apex[0]) + 8, v.py(apex[1]) - 8);
  const landing = landingOf(latest);
  if (landing) {
    ctx.fillStyle = "#070";
    ctx.beginPath(); ctx.arc(v.px(landing.position[0]), v.py(landing.position[1]), 5, 0, 2 * Math.PI); ctx.fill();
    ctx.fillText(`landing ${fmt(landing.position[0], 5)} m`, v.px(landing.position[0]) - 120, v.py(landing.position[1]) - 10);
  }
}

// The ball's velocity (4 px per m/s), its acceleration and every force on it at record j, the run's
// own (gravity, the drag, the wind), and their sum dashed (the weight 60 px
// long); a force that is the whole net force is labelled so, and drawn once.
const FORCE_COLOURS = { gravity: "#36c", drag: "#b60", wind: "#0a8", net: "#000" };
function vectors(v, j) {
  const ctx = $("canvas").getContext("2d"), tr = latest.trajectory, s = latest.settings;
  const [x, y] = tr.x[j][0];
  arrow(ctx, v, x, y, ...tr.v[j][0], "#c33", 4, "v");
  const scale = 60 / (s.mass * s.g);
  if (tr.forces.net) { // its acceleration, the net force over its mass (4 px per m/s²)
    const [fx, fy] = tr.forces.net[j][0];
    arrow(ctx, v, x, y, fx / s.mass, fy / s.mass, "#808", 4, "a");
  }
  const acting = Object.entries(tr.forces).filter(([name, F]) => name !== "net" && Math.hypot(...F[j][0]) > 0);
  const whole = acting.length === 1;
  for (const [name, F] of acting) arrow(ctx, v, x, y, ...F[j][0], FORCE_COLOURS[name] || "#555", scale, whole ? `${name} = net` : name);
  if (whole || !tr.forces.net) return;
  ctx.save(); ctx.setLineDash([6, 4]);
  arrow(ctx, v, x, y, ...tr.forces.net[j][0], FORCE_COLOURS.net, scale, "net");
  ctx.restore();
}

function draw(probe = null) {
  const v = scene();
  if (latest) vectors(v, probe === null ? 0 : probe);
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
for (const k of [...ids.filter((k) => k !== "target"), "drag", "method"]) $(k).addEventListener("input", refresh);
$("target").addEventListener("input", () => { showOutputs(); draw(); }); // (no new run)
for (const k of ["compare"]) $(k).addEventListener("input", refresh);
$("fire").addEventListener("click", fire);
$("clear").addEventListener("click", () => { kept.length = 0; draw(); });
$("as-scenario").addEventListener("click", () => { window.location.href = scenarioLink(scenarioText(settings())); });
$("canvas").addEventListener("mousemove", probeAt);
refresh();
