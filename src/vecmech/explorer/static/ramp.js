// The ramp page: a block on a rough incline (a vecmech surface with Coulomb
// friction), launched up or down it or released at rest, and pushed along it by a
// constant force if asked; it sticks, slides, stops
// and slips at the run's exact event times, with its free-body diagram drawn from
// the run's own forces and the heat friction makes in the energy bars.
import { animate, arrow, axes, coalesced, energyBars, fmt, runPage, scenarioLink, view } from "/static/explorer.js";

const $ = (id) => document.getElementById(id);
const ids = ["angle", "mu_s", "mu_k", "speed", "push", "mass", "g", "dt", "duration"];

function settings() {
  const s = Object.fromEntries(ids.map((k) => [k, Number($(k).value)]));
  s.mu_k = Math.min(s.mu_k, s.mu_s); // (kinetic friction is never above static)
  s.method = $("method").value;
  return s;
}

// The direction up the ramp and the ramp's outward normal, for angle `deg`.
export function directions(deg) {
  const a = (deg * Math.PI) / 180;
  return { up: [Math.cos(a), Math.sin(a)], normal: [-Math.sin(a), Math.cos(a)] };
}

export function scenarioText(s) {
  const { up, normal } = directions(s.angle);
  const every = Math.max(1, Math.ceil(s.duration / s.dt / 1500));
  return `# A block on a rough ramp from the explorer's ramp page: ${s.angle} deg, mu_s ${s.mu_s}, mu_k ${s.mu_k}.
[simulation]
dimensions = 2
method = "${s.method}"
dt = "${s.dt} s"
t_end = "${s.duration} s"
record_every = ${every}

[[particles]]
name = "block"
mass = "${s.mass} kg"
position = [0.0, 0.0]
velocity = [${s.speed * up[0]}, ${s.speed * up[1]}]

[[forces]]
kind = "uniform_gravity"
name = "gravity"
g = [0.0, ${-s.g}]

${s.push === 0 ? "" : `
[[forces]]
kind = "constant"
name = "push"
force = [${s.push * up[0]}, ${s.push * up[1]}]
`}
[[constraints]]
kind = "surface"
name = "ramp"
particle = "block"
shape = { kind = "plane", point = [0.0, 0.0], normal = [${normal[0]}, ${normal[1]}] }
mu_s = ${s.mu_s}
mu_k = ${s.mu_k}
`;
}

// The closed forms of a block launched up the ramp at v0 > 0 and pushed up it by
// P: it decelerates at g (sin α + μk cos α) - P / m and stops after v0 / that,
// v0² / (2 that) up the ramp; to hold it at rest friction must give m g sin α - P.
export function closedForms(s) {
  const a = (s.angle * Math.PI) / 180;
  const normal = s.mass * s.g * Math.cos(a);
  const up = s.g * (Math.sin(a) + s.mu_k * Math.cos(a)) - s.push / s.mass;
  const stop = s.speed > 0 && up > 0 ? s.speed / up : null;
  return {
    normal, needed: Math.abs(s.mass * s.g * Math.sin(a) - s.push), limit: s.mu_s * normal,
    stop, distance: stop === null ? null : (s.speed * s.speed) / (2 * up),
  };
}

const drawn = ["t", "x", "kinetic", "potential", "work", "forces"];

async function update() {
  for (const k of ids) $(k).nextElementSibling.textContent = $(k).value;
  const s = settings();
  $("mu_k").nextElementSibling.textContent = String(s.mu_k);
  const toml = scenarioText(s);
  const data = await runPage(toml, drawn);
  if (data === null) return;
  readouts(s, data.summary);
  play(s, data.trajectory);
}

function show(id, value, digits, scale = 0) {
  $(id).textContent = value === null ? "–" : fmt(value, digits, scale);
  $(id).dataset.value = value === null ? "" : String(value);
}

function readouts(s, summary) {
  const c = closedForms(s);
  show("normal", c.normal, 7);
  show("needed", c.needed, 7);
  show("limit", c.limit, 7);
  show("stop-exact", c.stop, 10);
  const changes = summary.events.filter((e) => e.name === "ramp");
  const stop = changes.find((e) => e.direction === "stop");
  show("stop", s.speed > 0 && stop ? stop.t : null, 10);
  const { up } = directions(s.angle);
  show("distance", s.speed > 0 && stop ? stop.position[0] * up[0] + stop.position[1] * up[1] : null, 8);
  show("heat", -summary.work["ramp friction"], 6, summary.energy.numerical_error.scale);
  show("push-work", summary.work.push ?? 0, 6, summary.energy.numerical_error.scale);
  $("transitions").textContent = changes.length
    ? changes.map((e) => `${e.direction} at ${fmt(e.t, 6)} s`).join(", ") : "none";
}

// The block on the ramp in real time, with its forces; energy bars with the heat.
function play(s, tr) {
  const canvas = $("canvas"), ctx = canvas.getContext("2d");
  const { up, normal } = directions(s.angle);
  const along = tr.x.map((row) => row[0][0] * up[0] + row[0][1] * up[1]);
  const lo = Math.min(0, ...along) - 0.5, hi = Math.max(0, ...along) + 0.5;
  const xs = [lo * up[0], hi * up[0]], ys = [lo * up[1], hi * up[1]];
  const span = hi - lo;
  const v = view(canvas, Math.min(...xs) - 0.15 * span, Math.max(...xs) + 0.15 * span,
    Math.min(...ys) - 0.3 * span, Math.max(...ys) + 0.3 * span);
  const F = tr.forces;
  const scale = (0.4 * span * v.s) / Math.max(s.mass * s.g, 1e-12);
  const heat = (k) => -tr.work["ramp friction"][k];
  const Emin = Math.min(...tr.potential);
  const top = Math.max(...tr.kinetic.map((ke, k) => ke + tr.potential[k] - Emin + heat(k))) + 1e-12;
  const background = () => {
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    axes(ctx, v, canvas);
    ctx.strokeStyle = "#765"; ctx.lineWidth = 4; ctx.beginPath();
    ctx.moveTo(v.px(xs[0]), v.py(ys[0])); ctx.lineTo(v.px(xs[1]), v.py(ys[1])); ctx.stroke();
  };
  const overlay = (k) => {
    const [x, y] = tr.x[k][0];
    const h = 0.08 * span; // the block: a square on the ramp's face
    const c = [x + 0.5 * h * normal[0], y + 0.5 * h * normal[1]];
    ctx.fillStyle = "#98a"; ctx.beginPath();
    for (const [i, [a, b]] of [[-1, -1], [1, -1], [1, 1], [-1, 1]].entries()) {
      const px = c[0] + 0.5 * h * (a * up[0] + b * normal[0]), py = c[1] + 0.5 * h * (a * up[1] + b * normal[1]);
      if (i === 0) ctx.moveTo(v.px(px), v.py(py)); else ctx.lineTo(v.px(px), v.py(py));
    }
    ctx.closePath(); ctx.fill();
    // gravity and the net force act at the block's centre, the ramp's forces at
    // its face on the ramp (the net force dashed)
    const styles = { gravity: "#c33", ramp: "#36c", "ramp friction": "#2a2", push: "#a3a", net: "#000" };
    const LABELS = { gravity: "W", ramp: "N", "ramp friction": "f", push: "P", net: "net" };
    const at = { gravity: c, net: c, push: c, ramp: [x, y], "ramp friction": [x, y] };
    for (const [name, colour] of Object.entries(styles)) {
      if (!F[name]) continue;
      const [fx, fy] = F[name][k][0];
      ctx.setLineDash(name === "net" ? [6, 4] : []);
      if (Math.hypot(fx, fy) > 0) arrow(ctx, v, at[name][0], at[name][1], fx, fy, colour, scale, LABELS[name]);
    }
    ctx.setLineDash([]);
    ctx.font = "14px sans-serif";
    let line = 20;
    for (const [name, colour] of Object.entries(styles)) {
      const f = F[name] ? Math.hypot(...F[name][k][0]) : 0;
      if (name === "push" && !F.push) continue;
      ctx.fillStyle = colour; ctx.fillText(`${name === "ramp" ? "normal force" : name} ${fmt(f, 4)} N`, 10, line);
      line += 18;
    }
    ctx.fillStyle = "#444"; ctx.fillText(`t = ${fmt(tr.t[k], 4)} s`, 10, line);
    energyBars($("bars"), tr.kinetic[k], tr.potential[k] - Emin, top, heat(k));
  };
  animate(canvas, v, tr.t, [], background, [], 1, overlay);
}

const refresh = coalesced(update);
for (const k of [...ids, "method"]) $(k).addEventListener("input", refresh);
$("as-scenario").addEventListener("click", () => { window.location.href = scenarioLink(scenarioText(settings())); });
refresh();
