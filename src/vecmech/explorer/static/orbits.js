// The orbits page: two or three bodies under their mutual gravity; the energy
// and momentum drift of the chosen method, drawn as they come from the server.
import { animate, arrow, axes, bounds, coalesced, fmt, paths, polyline, runPage, scenarioLink, view } from "/static/explorer.js";

const $ = (id) => document.getElementById(id);
const ids = ["m1", "m2", "m3", "f", "G", "dt", "steps"];
const colours = ["#c90", "#36c", "#393"];

function settings() {
  const s = Object.fromEntries(ids.map((k) => [k, Number($(k).value)]));
  s.bodies = Number($("bodies").value);
  s.method = $("method").value;
  return s;
}

// Bodies about their centre of mass at rest: the planet at distance 1 from the
// star, the outer planet at 2.5, each with `f` times the circular speed about
// the mass inside its orbit.
function bodies(s) {
  const out = [{ name: "star", m: s.m1, x: 0, vy: 0 }];
  const inner = s.m1 + s.m2;
  out.push({ name: "planet", m: s.m2, x: 1, vy: s.f * Math.sqrt((s.G * inner) / 1) });
  if (s.bodies === 3) out.push({ name: "outer", m: s.m3, x: -2.5, vy: -s.f * Math.sqrt((s.G * (inner + s.m3)) / 2.5) });
  const M = out.reduce((a, b) => a + b.m, 0);
  const cx = out.reduce((a, b) => a + b.m * b.x, 0) / M, cv = out.reduce((a, b) => a + b.m * b.vy, 0) / M;
  return out.map((b) => ({ ...b, x: b.x - cx, vy: b.vy - cv }));
}

export function scenarioText(s) {
  const every = Math.max(1, Math.ceil(s.steps / 1000));
  let t = `# ${s.bodies} bodies from the explorer's orbits page (G = ${s.G}).
[simulation]
dimensions = 2
method = "${s.method}"
dt = ${s.dt}
max_steps = ${s.steps}
record_every = ${every}
`;
  for (const b of bodies(s)) {
    t += `\n[[particles]]\nname = "${b.name}"\nmass = ${b.m}\nposition = [${b.x}, 0.0]\nvelocity = [0.0, ${b.vy}]\n`;
  }
  t += `\n[[forces]]\nkind = "newtonian_gravity"\nname = "gravity"\nG = ${s.G}\n`;
  return t;
}

// The trajectory arrays this page draws (the server sends only these).
const drawn = ["t", "x", "v", "kinetic", "potential", "momentum"];

async function update() {
  for (const k of ids) $(k).nextElementSibling.textContent = $(k).value;
  const s = settings();
  const data = await runPage(scenarioText(s), drawn);
  if (data === null) return;
  const tr = data.trajectory;
  const E = tr.kinetic.map((k, i) => k + tr.potential[i]);
  const drift = E.map((e) => (e - E[0]) / Math.abs(E[0]));
  const p0 = tr.momentum[0];
  const dp = tr.momentum.map((p) => Math.hypot(...p.map((c, j) => c - p0[j])));
  const d = $("drift");
  d.textContent = fmt(drift[drift.length - 1], 3);
  d.dataset.value = String(drift[drift.length - 1]);
  $("dp").textContent = fmt(dp[dp.length - 1], 3);
  const canvas = $("canvas"), ctx = canvas.getContext("2d");
  const ps = paths(tr);
  const [x0, x1, y0, y1] = bounds(ps, Infinity);
  const v = view(canvas, x0, x1, y0, y1);
  const background = () => {
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    axes(ctx, v, canvas);
    ps.forEach((p, i) => polyline(ctx, v, p, colours[i % colours.length], 1.5));
  };
  background();
  // each body's velocity, the fastest 60 px long
  const vmax = Math.max(...tr.v.flat().map((u) => Math.hypot(...u)), 1e-300);
  const velocities = (k) => tr.v[k].forEach((u, i) =>
    arrow(ctx, v, ...tr.x[k][i], ...u, colours[i % colours.length], 60 / vmax, "v"));
  animate(canvas, v, tr.t, ps, background, colours, (tr.t[tr.t.length - 1] || 1) / 8, velocities);
  plot($("drift-plot"), tr.t, drift, "relative energy drift (E - E0) / |E0| against time");
  plot($("momentum-plot"), tr.t, dp, "|P - P0|, the total momentum's change, against time");
}

function plot(canvas, t, y, title) {
  const ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const pad = 40, w = canvas.width - 2 * pad, h = canvas.height - 2 * pad;
  const lo = Math.min(...y, 0), hi = Math.max(...y, 0), span = hi - lo || 1;
  const px = (s) => pad + (s / (t[t.length - 1] || 1)) * w, py = (s) => canvas.height - pad - ((s - lo) / span) * h;
  ctx.strokeStyle = "#888"; ctx.strokeRect(pad, pad, w, h);
  ctx.fillStyle = "#444"; ctx.font = "12px sans-serif";
  ctx.fillText(title, pad, pad - 8);
  ctx.fillText(fmt(hi, 3), 2, pad + 4); ctx.fillText(fmt(lo, 3), 2, canvas.height - pad);
  ctx.strokeStyle = "#c33"; ctx.lineWidth = 1.5; ctx.beginPath();
  y.forEach((s, i) => (i ? ctx.lineTo(px(t[i]), py(s)) : ctx.moveTo(px(t[i]), py(s))));
  ctx.stroke();
}

const refresh = coalesced(update);
for (const k of [...ids, "bodies", "method"]) $(k).addEventListener("input", refresh);
$("as-scenario").addEventListener("click", () => { window.location.href = scenarioLink(scenarioText(settings())); });
refresh();
