// The bouncing-ball page: the same ball with contacts at their exact times and
// with the chapter's clamp rule, side by side; the total energy against time.
import { animate, api, arrow, axes, coalesced, errorText, fmt, paths, polyline, scenarioLink, view } from "/static/explorer.js";

const $ = (id) => document.getElementById(id);
const ids = ["e", "width", "height", "vx", "vy", "dt", "t_end"];

function settings() {
  const s = Object.fromEntries(ids.map((k) => [k, Number($(k).value)]));
  s.method = $("method").value;
  return s;
}

export function scenarioText(s, resolve) {
  const every = Math.max(1, Math.ceil(s.t_end / s.dt / 3000));
  return `# A ball in a box from the explorer's bouncing-ball page (${resolve} contacts).
[simulation]
dimensions = 2
method = "${s.method}"
dt = "${s.dt} s"
t_end = "${s.t_end} s"
record_every = ${every}

[[particles]]
name = "ball"
mass = "1 kg"
position = [0.0, ${s.height / 2}]
velocity = [${s.vx}, ${s.vy}]

[[forces]]
kind = "uniform_gravity"
name = "gravity"
g = [0.0, -9.81]

[boundary]
kind = "box"
min = [${-s.width / 2}, 0.0]
max = [${s.width / 2}, ${s.height}]
restitution = ${s.e}
resolve = "${resolve}"
`;
}

// The trajectory arrays this page draws (the server sends only these).
const drawn = ["t", "x", "v", "kinetic", "potential"];

async function update() {
  for (const k of ids) $(k).nextElementSibling.textContent = $(k).value;
  const s = settings();
  const [exact, clamp] = await Promise.all(
    ["exact", "clamp"].map((r) => api("/api/run", { scenario: scenarioText(s, r), fields: drawn })),
  );
  const bad = [exact, clamp].find((r) => r.status !== 200);
  if (bad) { $("error").textContent = errorText(bad.data.error); return; }
  $("error").textContent = "";
  draw(s, exact.data, clamp.data);
  const row = (label, a, b) => `<tr><th>${label}</th><td>${a}</td><td>${b}</td></tr>`;
  const es = exact.data.summary, cs = clamp.data.summary;
  const ec = exact.data.trajectory, cc = clamp.data.trajectory;
  const scale = (sum) => sum.energy.numerical_error.scale;
  const count = (sum) => (Array.isArray(sum.contacts) ? sum.contacts.length : sum.contacts.count);
  $("ledger").innerHTML =
    row("", "exact", "clamp") +
    row("contacts", count(es), count(cs)) +
    row("walls' work (J)", fmt(es.boundary_work, 6, scale(es)), fmt(cs.boundary_work, 6, scale(cs))) +
    row("final energy (J)", fmt(es.energy.total.final, 6), fmt(cs.energy.total.final, 6)) +
    row("residual (J)", fmt(es.work_residual, 3, scale(es)), fmt(cs.work_residual, 3, scale(cs)));
  $("ledger").dataset.exactContacts = String(count(es));
  $("ledger").dataset.exactResidual = String(es.work_residual);
  $("ledger").dataset.points = String(ec.t.length + cc.t.length);
}

function draw(s, exact, clamp) {
  const canvas = $("canvas"), ctx = canvas.getContext("2d");
  const v = view(canvas, -s.width / 2, s.width / 2, 0, s.height);
  const background = () => {
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    axes(ctx, v, canvas);
    ctx.strokeStyle = "#222"; ctx.lineWidth = 2;
    ctx.strokeRect(v.px(-s.width / 2), v.py(s.height), s.width * v.s, s.height * v.s);
    polyline(ctx, v, paths(clamp.trajectory)[0], "rgba(50,100,200,0.7)", 1.2);
    polyline(ctx, v, paths(exact.trajectory)[0], "#c33", 1.5);
  };
  background();
  // both balls bounce in real time (the exact run's recorded times)
  const both = [paths(exact.trajectory)[0], paths(clamp.trajectory)[0]];
  // the exact ball's velocity, its fastest 60 px long
  const tr = exact.trajectory, vmax = Math.max(...tr.v.map((row) => Math.hypot(...row[0])), 1e-300);
  const velocity = (k) => arrow(ctx, v, ...tr.x[k][0], ...tr.v[k][0], "#c33", 60 / vmax, "v");
  animate(canvas, v, tr.t, both, background, ["#c33", "#36c"], 1, velocity);
  const e = $("energy"), ex = e.getContext("2d");
  ex.clearRect(0, 0, e.width, e.height);
  const total = (tr) => tr.t.map((t, k) => [t, tr.kinetic[k] + tr.potential[k]]);
  const a = total(exact.trajectory), b = total(clamp.trajectory);
  const top = Math.max(...a.map((p) => p[1]), ...b.map((p) => p[1]), 1e-9);
  const pad = 30, w = e.width - 2 * pad, h = e.height - 2 * pad;
  const px = (t) => pad + (t / s.t_end) * w, py = (y) => e.height - pad - (y / top) * h;
  ex.strokeStyle = "#888"; ex.strokeRect(pad, pad, w, h);
  ex.fillStyle = "#444"; ex.font = "12px sans-serif"; ex.fillText("total energy (J) against time", pad, pad - 8);
  for (const [pts, colour] of [[b, "#36c"], [a, "#c33"]]) {
    ex.strokeStyle = colour; ex.lineWidth = 1.5; ex.beginPath();
    pts.forEach(([t, y], i) => (i ? ex.lineTo(px(t), py(y)) : ex.moveTo(px(t), py(y))));
    ex.stroke();
  }
}

const refresh = coalesced(update);
for (const k of [...ids, "method"]) $(k).addEventListener("input", refresh);
$("as-scenario").addEventListener("click", () => { window.location.href = scenarioLink(scenarioText(settings(), "exact")); });
refresh();
