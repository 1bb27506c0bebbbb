// The scenario page: any scenario file, validated as you type (the field-named
// error of `vecmech run`), run, drawn and downloadable.
import { animate, api, axes, bounds, download, errorText, paths, polyline, view } from "/static/explorer.js";

const $ = (id) => document.getElementById(id);
const colours = ["#c33", "#36c", "#393", "#c90", "#939", "#099"];
const EXAMPLE = `# A ball thrown at 15 m/s and 45 degrees, landing found exactly.
[simulation]
dimensions = 2
method = "verlet"
dt = "0.01 s"
max_steps = 1000

[[particles]]
name = "ball"
mass = "1 kg"
position = [0.0, 0.0]
velocity = [10.6066, 10.6066]

[[forces]]
kind = "uniform_gravity"
name = "gravity"
g = [0.0, -9.81]

[[events]]
name = "ground"
axis = "y"
value = 0.0
direction = "down"
terminal = true
`;
let last = null;
let timer = null;
let ticket = 0;

async function validate() {
  const mine = ++ticket;
  const { status, data } = await api("/api/validate", { scenario: $("text").value });
  if (mine !== ticket) return;
  const out = $("status");
  if (status === 200) {
    out.className = "readout ok";
    out.textContent = `valid: ${data.particles} particle(s) in ${data.dimensions}-D`;
  } else {
    out.className = "readout error";
    out.textContent = errorText(data.error);
  }
  return status === 200;
}

function csv(tr) {
  const d = tr.x[0][0].length;
  const axes = ["x", "y", "z"].slice(0, d);
  const lines = [["t", "particle", ...axes, ...axes.map((a) => "v" + a)].join(",")];
  tr.t.forEach((t, k) => tr.names.forEach((name, i) => lines.push([t, name, ...tr.x[k][i], ...tr.v[k][i]].join(","))));
  return lines.join("\n") + "\n";
}

async function run() {
  const { status, data } = await api("/api/run", { scenario: $("text").value });
  if (status !== 200) {
    $("message").className = "readout error";
    $("message").textContent = errorText(data.error);
    return;
  }
  last = data;
  $("message").className = "readout";
  $("message").textContent = `${data.summary.status}: ${data.summary.message}`;
  $("get-csv").disabled = false;
  $("get-summary").disabled = false;
  const canvas = $("canvas"), ctx = canvas.getContext("2d");
  const ps = paths(data.trajectory);
  const [x0, x1, y0, y1] = bounds(ps, Infinity);
  const v = view(canvas, x0, x1, y0, y1);
  const background = () => {
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    axes(ctx, v, canvas);
    ps.forEach((p, i) => polyline(ctx, v, p, colours[i % colours.length]));
  };
  background();
  // the particles move along their paths, a run of any length in about five seconds
  const tr = data.trajectory;
  const span = tr.t[tr.t.length - 1] || 1;
  animate(canvas, v, tr.t, ps.slice(0, 50), background, colours, span / 5);
}

$("text").addEventListener("input", () => { clearTimeout(timer); timer = setTimeout(validate, 150); });
$("run").addEventListener("click", run);
$("get-toml").addEventListener("click", () => download("scenario.toml", $("text").value, "application/toml"));
$("get-csv").addEventListener("click", () => last && download("trajectory.csv", csv(last.trajectory), "text/csv"));
$("get-summary").addEventListener("click", () => last && download("summary.json", JSON.stringify(last.summary, null, 2), "application/json"));
$("text").value = window.location.hash.length > 1 ? decodeURIComponent(window.location.hash.slice(1)) : EXAMPLE;
validate();
