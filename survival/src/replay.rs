//! `replay.html`: one self-contained page (no server, no network) that plays
//! a survival run back, as the paper's modified simulator display did
//! (Figure 8): the arena and the robot, the network with the selected node
//! highlighted and the energy each link carries, the states, the goals and
//! the battery gauge; play, pause, step and a time slider.
//!
//! The page reads `#step=N` (start at step N) and `#clicks=K` (press "step"
//! K times after loading) from its address, and writes what it shows into
//! `#status` (`data-step`, `data-selected`, `data-battery`) and how many arena
//! pixels it drew (`data-drawn`), so a headless browser can check it.

use cambrain_khepera::World;
use serde_json::json;

use crate::figures::{COLOURS, LABELS};
use crate::{Trace, BEHAVIOURS, GOALS, PROPOSITIONS};

fn r1(v: f64) -> f64 {
    (v * 10.0).round() / 10.0
}

fn r2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

/// The data the page plays, as JSON.
pub fn data(trace: &Trace, world: &World) -> serde_json::Value {
    let runs: Vec<[i32; 3]> = world.bitmap.runs().into_iter().map(|(x, y, n)| [x, y, n]).collect();
    let lamps: Vec<[f64; 2]> = world.lamps().iter().map(|l| [l.x, l.y]).collect();
    let rows = &trace.rows;
    let props: Vec<u8> = rows
        .iter()
        .map(|r| r.props.iter().enumerate().fold(0u8, |a, (i, &p)| a | ((p as u8) << i)))
        .collect();
    json!({
        "world": { "name": world.name, "runs": runs, "lamps": lamps, "area": [trace.area.0, trace.area.1, trace.area.2] },
        "nodes": BEHAVIOURS,
        "labels": LABELS,
        "colours": COLOURS.iter().map(|c| format!("rgb({},{},{})", c[0], c[1], c[2])).collect::<Vec<_>>(),
        "propositions": PROPOSITIONS,
        "goals": GOALS,
        "links": trace.links,
        "summary": trace.summary,
        "x": rows.iter().map(|r| r1(r.x)).collect::<Vec<_>>(),
        "y": rows.iter().map(|r| r1(r.y)).collect::<Vec<_>>(),
        "h": rows.iter().map(|r| r1(r.heading_deg)).collect::<Vec<_>>(),
        "battery": rows.iter().map(|r| r.battery).collect::<Vec<_>>(),
        "selected": rows.iter().map(|r| r.selected.map_or(-1, |s| s as i64)).collect::<Vec<_>>(),
        "activation": rows.iter().map(|r| r.activation.map(r2)).collect::<Vec<_>>(),
        "flow": rows.iter().map(|r| r.link_flow.iter().map(|&f| r2(f)).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "theta": rows.iter().map(|r| r2(r.theta)).collect::<Vec<_>>(),
        "props": props,
        "goal_values": rows.iter().map(|r| r.goals.map(r2)).collect::<Vec<_>>(),
    })
}

/// The page.
pub fn html(trace: &Trace, world: &World) -> String {
    // `</` cannot appear inside the JSON (names are ours), but escape it anyway
    // so the script element cannot be closed early.
    let data = data(trace, world).to_string().replace("</", "<\\/");
    PAGE.replace("/*DATA*/null", &data)
}

const PAGE: &str = r##"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>cambrain survival replay</title>
<style>
body { font-family: system-ui, sans-serif; margin: 16px; color: #222; background: #fafafa; }
h1 { font-size: 18px; margin: 0 0 4px 0; }
#sub { color: #666; font-size: 13px; margin-bottom: 10px; }
#panes { display: flex; gap: 16px; flex-wrap: wrap; }
canvas { background: #fff; border: 1px solid #ccc; }
#controls { margin: 10px 0; display: flex; gap: 8px; align-items: center; }
#slider { width: 520px; }
#side { font-size: 13px; min-width: 260px; }
.prop { margin: 2px 0; }
.dot { display: inline-block; width: 10px; height: 10px; border-radius: 5px; margin-right: 6px; background: #ddd; }
.on { background: #2a2; }
.bar { height: 10px; background: #eee; width: 200px; display: inline-block; vertical-align: middle; }
.fill { height: 10px; background: #c33; }
#gauge { width: 240px; height: 22px; border: 1px solid #888; position: relative; background: #eee; }
#gaugefill { height: 100%; background: #3a3; }
#gaugetext { position: absolute; top: 2px; left: 8px; font-size: 13px; }
</style></head>
<body>
<h1>Survival run replay</h1>
<div id="sub"></div>
<div id="controls">
  <button id="play">play</button>
  <button id="back">&#9664; step</button>
  <button id="step">step &#9654;</button>
  <input id="slider" type="range" min="0" value="0">
  <label>speed <select id="speed"><option>1</option><option selected>10</option><option>50</option><option>200</option></select> steps/frame</label>
</div>
<div id="status" data-step="0" data-selected="" data-battery="" data-drawn="0"></div>
<div id="panes">
  <canvas id="arena" width="500" height="500"></canvas>
  <canvas id="net" width="460" height="500"></canvas>
  <div id="side">
    <b>Battery</b>
    <div id="gauge"><div id="gaugefill"></div><span id="gaugetext"></span></div>
    <p><b>States</b></p><div id="props"></div>
    <p><b>Goals</b></p><div id="goals"></div>
    <p><b>Legend</b></p><div id="legend"></div>
    <p style="color:#666">Links: solid = predecessor (backward, goal-driven), dashed = successor (forward, situation-driven), red = conflictor. Width = energy carried this step. Node fill = activation; thick ring = selected.</p>
  </div>
</div>
<script>
const D = /*DATA*/null;
const N = D.x.length;
const arena = document.getElementById('arena'), ac = arena.getContext('2d');
const net = document.getElementById('net'), nc = net.getContext('2d');
const slider = document.getElementById('slider');
const status = document.getElementById('status');
slider.max = Math.max(0, N - 1);
let t = 0, playing = false;
document.getElementById('sub').textContent =
  `${D.world.name} · policy ${D.summary.policy} · seed ${D.summary.seed} · ${D.summary.steps_survived} steps survived · ${D.summary.recharges} recharges (paper: 4690 steps, 13 recharges)`;

// The arena: 1 px = 2 mm, drawn once off screen.
const bg = document.createElement('canvas'); bg.width = 500; bg.height = 500;
{
  const g = bg.getContext('2d');
  g.fillStyle = '#fcfcf8'; g.fillRect(0, 0, 500, 500);
  const [axm, aym, ar] = D.world.area;
  g.fillStyle = '#fff0be'; g.beginPath(); g.arc(axm / 2, aym / 2, ar / 2, 0, 2 * Math.PI); g.fill();
  g.fillStyle = '#5a5a62';
  for (const [x, y, w] of D.world.runs) g.fillRect(x, y, w, 1);
  for (const [lx, ly] of D.world.lamps) { g.fillStyle = '#f0be14'; g.beginPath(); g.arc(lx / 2, ly / 2, 5, 0, 2 * Math.PI); g.fill(); }
}
const colour = s => s < 0 ? '#999' : D.colours[s];

function drawArena() {
  ac.drawImage(bg, 0, 0);
  const from = Math.max(0, t - 600);
  ac.lineWidth = 1.5;
  for (let i = from + 1; i <= t && i < N; i++) {
    ac.strokeStyle = colour(D.selected[i - 1]);
    ac.beginPath(); ac.moveTo(D.x[i - 1] / 2, D.y[i - 1] / 2); ac.lineTo(D.x[i] / 2, D.y[i] / 2); ac.stroke();
  }
  if (N === 0) return;
  const x = D.x[t] / 2, y = D.y[t] / 2, a = D.h[t] * Math.PI / 180, r = 27.5 / 2;
  ac.fillStyle = colour(D.selected[t]); ac.strokeStyle = '#222'; ac.lineWidth = 1.5;
  ac.beginPath(); ac.arc(x, y, r, 0, 2 * Math.PI); ac.fill(); ac.stroke();
  ac.beginPath(); ac.moveTo(x, y); ac.lineTo(x + r * Math.cos(a), y - r * Math.sin(a)); ac.stroke();
}

// The network: four nodes on a diamond.
const pos = [[230, 80], [390, 250], [230, 420], [70, 250]];
function arrow(x0, y0, x1, y1, bend, w, style, dashed) {
  const mx = (x0 + x1) / 2, my = (y0 + y1) / 2, dx = x1 - x0, dy = y1 - y0, L = Math.hypot(dx, dy) || 1;
  const cx = mx - dy / L * bend, cy = my + dx / L * bend;
  // Shorten to the node rims (radius 38).
  const s0 = 38 / L, s1 = 1 - 38 / L;
  const qx = (u) => (1 - u) * (1 - u) * x0 + 2 * u * (1 - u) * cx + u * u * x1;
  const qy = (u) => (1 - u) * (1 - u) * y0 + 2 * u * (1 - u) * cy + u * u * y1;
  nc.strokeStyle = style; nc.lineWidth = w; nc.setLineDash(dashed ? [6, 4] : []);
  nc.beginPath(); nc.moveTo(qx(s0), qy(s0));
  for (let u = s0; u <= s1; u += 0.02) nc.lineTo(qx(u), qy(u));
  nc.stroke(); nc.setLineDash([]);
  const ex = qx(s1), ey = qy(s1), bx = qx(s1 - 0.05), by = qy(s1 - 0.05);
  const ang = Math.atan2(ey - by, ex - bx);
  nc.fillStyle = style; nc.beginPath(); nc.moveTo(ex, ey);
  nc.lineTo(ex - 10 * Math.cos(ang - 0.4), ey - 10 * Math.sin(ang - 0.4));
  nc.lineTo(ex - 10 * Math.cos(ang + 0.4), ey - 10 * Math.sin(ang + 0.4)); nc.fill();
}
function drawNet() {
  nc.clearRect(0, 0, net.width, net.height);
  const flow = N ? D.flow[t] : [];
  const act = N ? D.activation[t] : [0, 0, 0, 0];
  const maxA = Math.max(1, ...act);
  D.links.forEach(([kind, from, to], k) => {
    const f = flow[k] || 0;
    const bend = kind === 'successor' ? 22 : (kind === 'predecessor' ? -22 : 0);
    const style = kind === 'conflictor' ? 'rgba(200,40,40,0.8)' : (f > 0 ? 'rgba(30,90,200,0.85)' : 'rgba(120,120,120,0.35)');
    arrow(pos[from][0], pos[from][1], pos[to][0], pos[to][1], bend, 1 + Math.min(10, f / 2), style, kind === 'successor');
  });
  D.nodes.forEach((name, i) => {
    const [x, y] = pos[i];
    const v = act[i] / maxA;
    nc.fillStyle = `rgba(255,${Math.round(235 - 120 * v)},${Math.round(200 - 190 * v)},1)`;
    nc.beginPath(); nc.arc(x, y, 38, 0, 2 * Math.PI); nc.fill();
    const sel = N && D.selected[t] === i;
    nc.strokeStyle = sel ? D.colours[i] : '#777'; nc.lineWidth = sel ? 7 : 1.5;
    nc.stroke();
    nc.fillStyle = '#222'; nc.font = '12px sans-serif'; nc.textAlign = 'center';
    nc.fillText(D.labels[i].slice(2), x, y - 2);
    nc.fillText(act[i].toFixed(1), x, y + 14);
  });
  nc.textAlign = 'left'; nc.font = '13px sans-serif'; nc.fillStyle = '#222';
  nc.fillText(`threshold ${N ? D.theta[t].toFixed(1) : '-'}`, 10, 20);
}

function drawSide() {
  const bits = N ? D.props[t] : 0;
  document.getElementById('props').innerHTML = D.propositions.map((p, i) =>
    `<div class="prop"><span class="dot ${(bits >> i) & 1 ? 'on' : ''}"></span>${p.replace(/_/g, ' ')}</div>`).join('');
  const gv = N ? D.goal_values[t] : [0, 0];
  document.getElementById('goals').innerHTML = D.goals.map((g, i) =>
    `<div class="prop">${g.replace(/_/g, ' ')} ${gv[i].toFixed(2)} <span class="bar"><div class="fill" style="width:${Math.round(200 * gv[i])}px"></div></span></div>`).join('');
  const b = N ? D.battery[t] : 0;
  document.getElementById('gaugefill').style.width = `${Math.max(0, Math.min(100, b / 25))}%`;
  document.getElementById('gaugetext').textContent = `${b} / 2500`;
}
document.getElementById('legend').innerHTML = D.labels.map((l, i) =>
  `<div class="prop"><span class="dot" style="background:${D.colours[i]}"></span>${l}</div>`).join('');

function show() {
  drawArena(); drawNet(); drawSide();
  slider.value = t;
  const sel = N && D.selected[t] >= 0 ? D.nodes[D.selected[t]] : 'none';
  status.dataset.step = t; status.dataset.selected = sel; status.dataset.battery = N ? D.battery[t] : '';
  status.textContent = `step ${t} of ${N} · selected ${sel} · battery ${N ? D.battery[t] : '-'}`;
}
function go(n) { t = Math.max(0, Math.min(N - 1, n)); show(); }
document.getElementById('step').onclick = () => go(t + 1);
document.getElementById('back').onclick = () => go(t - 1);
slider.oninput = () => go(parseInt(slider.value, 10));
const playBtn = document.getElementById('play');
playBtn.onclick = () => { playing = !playing; playBtn.textContent = playing ? 'pause' : 'play'; if (playing) tick(); };
function tick() {
  if (!playing) return;
  if (t >= N - 1) { playing = false; playBtn.textContent = 'play'; return; }
  go(t + parseInt(document.getElementById('speed').value, 10));
  requestAnimationFrame(tick);
}
document.addEventListener('keydown', e => {
  if (e.key === ' ') { playBtn.click(); e.preventDefault(); }
  if (e.key === 'ArrowRight') go(t + 1);
  if (e.key === 'ArrowLeft') go(t - 1);
});

const args = new URLSearchParams(location.hash.slice(1));
go(parseInt(args.get('step') || '0', 10) || 0);
for (let k = parseInt(args.get('clicks') || '0', 10); k > 0; k--) document.getElementById('step').click();
{
  const px = ac.getImageData(0, 0, 500, 500).data;
  let drawn = 0;
  for (let i = 0; i < px.length; i += 4) if (px[i] < 250 || px[i + 1] < 250 || px[i + 2] < 240) drawn++;
  status.dataset.drawn = drawn;
}
document.body.dataset.ready = '1';
</script>
</body></html>
"##;
