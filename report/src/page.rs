//! `report.html`: one self-contained page (no server, no network) that
//! draws a run from its own numbers.
//!
//! The page writes what it drew into `#status`, so a headless browser can
//! check it: `data-modules` (names), `data-points` (generations drawn per
//! module), `data-best` (the highest best fitness per module), `data-hit`
//! (per module, how many of the best curve's points have the best line's
//! colour under them on the canvas), `data-drawn` (non-white pixels of the
//! fitness canvases) and `data-neurons` (neuron cells drawn per champion).

use cambrain_brain::CellType;
use serde_json::{json, Value};

use crate::figure::{BEST, MEAN, TARGET, VALIDATION, WORST};
use crate::RunData;

fn rgb(c: [u8; 3]) -> String {
    format!("rgb({},{},{})", c[0], c[1], c[2])
}

/// A champion's grown network, as the page draws it: one character per
/// cell (`.` blank, `N` neuron, `a` axon, `d` dendrite), index x + X*(y +
/// Y*z), and the input and output cells.
fn network(a: &cambrain_eval::artifact::Artifact) -> Value {
    let grown = a
        .chromosome()
        .map_err(|e| e.to_string())
        .and_then(|c| cambrain_brain::io::grow_for(&a.brain, &c, a.inputs.count()).map_err(|e| e.to_string()));
    match grown {
        Ok(g) => {
            let types: String = g
                .types
                .iter()
                .map(|t| match t {
                    CellType::Blank => '.',
                    CellType::Neuron => 'N',
                    CellType::Axon => 'a',
                    CellType::Dendrite => 'd',
                })
                .collect();
            json!({
                "dims": [g.dims.x(), g.dims.y(), g.dims.z()],
                "types": types,
                "inputs": g.io.inputs,
                "outputs": g.io.outputs,
                "counts": g.counts(),
                "growth_steps": g.growth_steps,
            })
        }
        Err(e) => json!({ "error": e }),
    }
}

/// Files beside the report that it links to, if they exist.
fn links(data: &RunData) -> Vec<Value> {
    let mut v = Vec::new();
    let mut add = |rel: &str, label: &str| {
        if data.dir.join(rel).is_file() {
            v.push(json!({ "href": rel, "label": label }));
        }
    };
    add("survival/replay.html", "survival replay (plays the run back)");
    add("survival/trajectory.png", "survival: trajectory");
    add("survival/actions.png", "survival: selected behaviours");
    add("survival/activation.png", "survival: activation levels");
    add("survival/zoom.png", "survival: zoom on a recharge");
    add("survival/summary.json", "survival: summary (JSON)");
    add("fitness.png", "fitness curves (PNG; also fitness.svg)");
    add("generations.csv", "every progress line (CSV)");
    add("summary.json", "run summary (JSON)");
    v
}

/// The data the page draws, as JSON.
pub fn data(d: &RunData) -> Value {
    let champions: Vec<Value> = d
        .artifacts
        .iter()
        .map(|(path, a)| {
            let rel = path
                .strip_prefix(&d.dir)
                .map(|p| p.display().to_string())
                .unwrap_or_else(|_| path.display().to_string());
            json!({
                "module": a.module,
                "file": rel,
                "hash": a.hash(),
                "generation": a.generation,
                "stages": a.stages,
                "validation": a.validation,
                "network": network(a),
            })
        })
        .collect();
    let rate: Vec<Value> = d
        .lines
        .iter()
        .filter(|p| p.validation.is_none())
        .map(|p| json!([p.elapsed_s, p.evaluations_per_s, p.evaluations]))
        .collect();
    let last = d.lines.last();
    json!({
        "run": d.run,
        "finished": d.finished,
        "evaluations": last.map(|p| p.evaluations),
        "elapsed_s": last.and_then(|p| p.elapsed_s),
        "curves": d.curves,
        "rate": rate,
        "champions": champions,
        "links": links(d),
        "colours": {
            "best": rgb(BEST), "mean": rgb(MEAN), "worst": rgb(WORST),
            "validation": rgb(VALIDATION), "target": rgb(TARGET),
        },
    })
}

/// The page.
pub fn html(d: &RunData) -> String {
    // Stage names come from experiment files: keep `</` from closing the
    // script element early.
    let data = data(d).to_string().replace("</", "<\\/");
    let title = d.run.replace('&', "&amp;").replace('<', "&lt;");
    PAGE.replace("/*DATA*/null", &data).replace("{{RUN}}", &title)
}

const PAGE: &str = r##"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>cambrain run {{RUN}}</title>
<style>
body { font-family: system-ui, sans-serif; margin: 16px; color: #222; background: #fafafa; max-width: 1100px; }
h1 { font-size: 20px; margin: 0 0 4px 0; }
h2 { font-size: 16px; margin: 22px 0 6px 0; }
.sub { color: #666; font-size: 13px; }
canvas { background: #fff; border: 1px solid #ccc; display: block; }
table { border-collapse: collapse; font-size: 13px; margin: 6px 0; }
td, th { border-bottom: 1px solid #ddd; padding: 3px 8px; text-align: right; }
td.l, th.l { text-align: left; }
.key span { display: inline-block; width: 12px; height: 12px; margin: 0 4px 0 12px; vertical-align: middle; }
.nets { display: flex; gap: 20px; flex-wrap: wrap; }
</style></head><body>
<h1>Run <span id="run"></span></h1>
<div class="sub" id="sub"></div>
<div id="status"></div>
<div id="modules"></div>
<h2>Evaluations per second</h2>
<canvas id="rate" width="900" height="200"></canvas>
<h2>Champions</h2>
<div id="champions"></div>
<h2>Files</h2>
<ul id="links"></ul>
<script>
const D = /*DATA*/null;
const C = D.colours;
const status = document.getElementById('status');
function el(tag, attrs, text) {
  const e = document.createElement(tag);
  for (const k in (attrs || {})) e.setAttribute(k, attrs[k]);
  if (text !== undefined) e.textContent = text;
  return e;
}
function f4(v) { return (v === null || v === undefined) ? '-' : v.toFixed(4); }
function ticks(lo, hi, n) {
  const span = Math.max(hi - lo, 1e-9), raw = span / n;
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map(m => m * mag).find(s => s >= raw);
  const out = [];
  for (let t = Math.ceil(lo / step) * step; t <= hi + step * 1e-9; t += step) out.push(Math.abs(t) < step * 1e-9 ? 0 : t);
  return out;
}
function frame(ctx, ax, xlabel, ylabel) {
  ctx.font = '11px sans-serif'; ctx.fillStyle = '#444'; ctx.strokeStyle = '#e6e6e6'; ctx.lineWidth = 1;
  for (const t of ticks(Math.max(ax.xmin, 0), ax.xmax, 8)) {
    const x = ax.px(t); ctx.beginPath(); ctx.moveTo(x, ax.y0); ctx.lineTo(x, ax.y0 + ax.h); ctx.stroke();
    ctx.textAlign = 'center'; ctx.fillText(String(+t.toFixed(6)), x, ax.y0 + ax.h + 15);
  }
  for (const t of ticks(ax.ymin, ax.ymax, 5)) {
    const y = ax.py(t); ctx.beginPath(); ctx.moveTo(ax.x0, y); ctx.lineTo(ax.x0 + ax.w, y); ctx.stroke();
    ctx.textAlign = 'right'; ctx.fillText(String(+t.toFixed(6)), ax.x0 - 6, y + 4);
  }
  ctx.strokeStyle = '#444'; ctx.strokeRect(ax.x0, ax.y0, ax.w, ax.h);
  ctx.textAlign = 'center'; ctx.fillText(xlabel, ax.x0 + ax.w / 2, ax.y0 + ax.h + 32);
  ctx.textAlign = 'left'; ctx.fillText(ylabel, ax.x0, ax.y0 - 8);
}
function axes(x0, y0, w, h, xmin, xmax, ymin, ymax) {
  const a = { x0, y0, w, h, xmin, xmax, ymin, ymax };
  a.px = x => x0 + (x - xmin) / Math.max(xmax - xmin, 1e-12) * w;
  a.py = y => y0 + h - (y - ymin) / Math.max(ymax - ymin, 1e-12) * h;
  return a;
}
function polyline(ctx, pts, colour, width) {
  if (pts.length < 2) return;
  ctx.strokeStyle = colour; ctx.lineWidth = width; ctx.lineJoin = 'round'; ctx.lineCap = 'round';
  ctx.beginPath(); ctx.moveTo(pts[0][0], pts[0][1]);
  for (const p of pts.slice(1)) ctx.lineTo(p[0], p[1]);
  ctx.stroke();
}
function parseRgb(s) { return s.match(/\d+/g).map(Number); }
function nonWhite(ctx, w, h) {
  const px = ctx.getImageData(0, 0, w, h).data; let n = 0;
  for (let i = 0; i < px.length; i += 4) if (px[i] < 250 || px[i + 1] < 250 || px[i + 2] < 250) n++;
  return n;
}
const points = [], bests = [], hits = [], neurons = [];
let drawn = 0;
document.getElementById('run').textContent = D.run;
document.getElementById('sub').textContent =
  (D.finished ? 'finished' : 'in progress (rebuild with: cambrain report DIR)') +
  ' · ' + (D.evaluations || 0) + ' evaluations' +
  (D.elapsed_s ? ' · ' + (D.elapsed_s / 60).toFixed(1) + ' min' : '');
for (const c of D.curves) {
  const box = document.getElementById('modules');
  box.appendChild(el('h2', {}, c.module));
  const key = el('div', { class: 'key sub' });
  for (const [name, col] of [['best', C.best], ['mean', C.mean], ['worst', C.worst], ['validation', C.validation], ['target', C.target]]) {
    const s = el('span'); s.style.background = col; key.appendChild(s); key.appendChild(document.createTextNode(name));
  }
  box.appendChild(key);
  const cv = el('canvas', { width: 900, height: 300, id: 'fitness-' + c.module });
  box.appendChild(cv);
  const ctx = cv.getContext('2d');
  ctx.fillStyle = '#fff'; ctx.fillRect(0, 0, cv.width, cv.height);
  const P = c.points;
  let lo = 0, hi = 1;
  for (const p of P) for (const v of [p.best, p.mean, p.worst, p.validation]) if (v !== null && isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  for (const s of c.stages) if (s.target !== null) { lo = Math.min(lo, s.target); hi = Math.max(hi, s.target); }
  const ax = axes(60, 30, 820, 220, -0.5, Math.max(P.length, 2) - 0.5, lo, hi);
  frame(ctx, ax, 'generation (all stages of the module, in order)', 'fitness');
  for (const s of c.stages) {
    const a = s.span[0] - 0.5, b = s.span[1] + 0.5;
    ctx.strokeStyle = '#999'; ctx.lineWidth = 1;
    if (s.span[0] > 0) { ctx.beginPath(); ctx.moveTo(ax.px(a), ax.y0); ctx.lineTo(ax.px(a), ax.y0 + ax.h); ctx.stroke(); }
    ctx.fillStyle = '#888'; ctx.textAlign = 'left'; ctx.font = '10px sans-serif';
    ctx.fillText(s.stage + ' ' + s.name, ax.px(a) + 3, ax.y0 + 12 + 11 * (s.stage % 2));
    if (s.target !== null) polyline(ctx, [[ax.px(a), ax.py(s.target)], [ax.px(b), ax.py(s.target)]], C.target, 1.5);
  }
  const series = f => P.filter(p => f(p) !== null && isFinite(f(p))).map(p => [ax.px(p.x), ax.py(f(p))]);
  polyline(ctx, series(p => p.worst), C.worst, 1.5);
  polyline(ctx, series(p => p.mean), C.mean, 1.5);
  ctx.fillStyle = C.validation;
  for (const [x, y] of series(p => p.validation)) { ctx.beginPath(); ctx.arc(x, y, 3.5, 0, 2 * Math.PI); ctx.fill(); }
  const best = series(p => p.best);
  polyline(ctx, best, C.best, 2);
  // Check the drawing against the numbers: the best line's colour under
  // every point of the best curve.
  const want = parseRgb(C.best);
  let hit = 0;
  for (const [x, y] of best) {
    const px = ctx.getImageData(Math.floor(x), Math.floor(y), 1, 1).data;
    if (Math.abs(px[0] - want[0]) + Math.abs(px[1] - want[1]) + Math.abs(px[2] - want[2]) < 90) hit++;
  }
  if (best.length === 1) hit = 1;
  points.push(P.length); hits.push(hit);
  bests.push(P.length ? String(Math.max(...P.map(p => p.best))) : '');
  drawn += nonWhite(ctx, cv.width, cv.height);
  const t = el('table');
  const hdr = el('tr');
  for (const h of ['stage', 'name', 'generations', 'best', 'mean', 'worst', 'validation', 'target', 'ended', 'evaluations']) hdr.appendChild(el('th', { class: h === 'name' ? 'l' : '' }, h));
  t.appendChild(hdr);
  for (const s of c.stages) {
    const r = el('tr');
    for (const v of [s.stage, s.name, s.generations, f4(s.best), f4(s.mean), f4(s.worst), f4(s.validation), f4(s.target), s.ended, s.evaluations]) r.appendChild(el('td', { class: v === s.name ? 'l' : '' }, String(v)));
    t.appendChild(r);
  }
  box.appendChild(t);
}
// Evaluations per second, over the run's progress lines.
{
  const cv = document.getElementById('rate'), ctx = cv.getContext('2d');
  ctx.fillStyle = '#fff'; ctx.fillRect(0, 0, cv.width, cv.height);
  const R = D.rate;
  const hi = Math.max(1, ...R.map(r => r[1]));
  const ax = axes(60, 20, 820, 130, 0, Math.max(R.length - 1, 1), 0, hi);
  frame(ctx, ax, 'generation (whole run)', 'evaluations/s');
  polyline(ctx, R.map((r, i) => [ax.px(i), ax.py(r[1])]), C.best, 1.5);
}
// Champions: how they were chosen, and their grown networks.
const CELL = { '.': '#ffffff', 'N': '#d62728', 'a': '#1f77b4', 'd': '#2ca02c' };
for (const ch of D.champions) {
  const box = document.getElementById('champions');
  box.appendChild(el('h2', {}, ch.module));
  box.appendChild(el('div', { class: 'sub' }, ch.file + ' · generation ' + ch.generation + ' of its last stage · sha256 ' + ch.hash.slice(0, 16) + '…'));
  const v = ch.validation;
  if (v) {
    box.appendChild(el('p', {}, 'Chosen on validation: ' + v.candidates.length + ' candidates, ' + v.trials + ' trials each in ' + Math.min(v.worlds.length, v.trials) + ' arenas.'));
    const t = el('table');
    const hdr = el('tr');
    for (const h of ['candidate', 'training', 'validation']) hdr.appendChild(el('th', {}, h));
    t.appendChild(hdr);
    v.candidates.forEach((c, i) => {
      const r = el('tr');
      for (const x of [i === 0 ? 'champion' : String(i + 1), f4(c[0]), f4(c[1])]) r.appendChild(el('td', {}, x));
      t.appendChild(r);
    });
    box.appendChild(t);
  } else {
    box.appendChild(el('p', {}, 'Chosen on training fitness (the experiment has no validation trials).'));
  }
  const n = ch.network;
  if (n.error) { box.appendChild(el('p', {}, 'The network does not grow: ' + n.error)); neurons.push(0); continue; }
  const [X, Y, Z] = n.dims, s = Math.max(4, Math.floor(Math.min(360 / X, 360 / Y)));
  box.appendChild(el('p', { class: 'sub' }, X + '×' + Y + (Z > 1 ? '×' + Z : '') + ' cells: ' + n.counts[1] + ' neurons (red), ' + n.counts[2] + ' axon cells (blue), ' + n.counts[3] + ' dendrite cells (green); inputs on the west border (black frames), outputs on the east (orange); grown in ' + n.growth_steps + ' steps.'));
  const nets = el('div', { class: 'nets' });
  let count = 0;
  const ins = new Set(n.inputs), outs = new Set(n.outputs);
  for (let z = 0; z < Z; z++) {
    const cv = el('canvas', { width: X * s + 1, height: Y * s + 1, id: 'net-' + ch.module + '-' + z });
    const ctx = cv.getContext('2d');
    ctx.fillStyle = '#fff'; ctx.fillRect(0, 0, cv.width, cv.height);
    for (let y = 0; y < Y; y++) for (let x = 0; x < X; x++) {
      const i = x + X * (y + Y * z), t = n.types[i];
      const py = (Y - 1 - y) * s;  // north (+y) at the top
      ctx.fillStyle = CELL[t]; ctx.fillRect(x * s, py, s, s);
      if (t === 'N') count++;
      ctx.strokeStyle = '#eee'; ctx.lineWidth = 1; ctx.strokeRect(x * s + 0.5, py + 0.5, s - 1, s - 1);
      if (ins.has(i) || outs.has(i)) { ctx.strokeStyle = ins.has(i) ? '#000' : '#f90'; ctx.lineWidth = 2; ctx.strokeRect(x * s + 1, py + 1, s - 2, s - 2); }
    }
    nets.appendChild(cv);
  }
  neurons.push(count);
  box.appendChild(nets);
}
if (!D.champions.length) document.getElementById('champions').appendChild(el('p', {}, 'No module finished yet.'));
for (const l of D.links) {
  const li = el('li'); li.appendChild(el('a', { href: l.href }, l.label)); document.getElementById('links').appendChild(li);
}
status.setAttribute('data-modules', D.curves.map(c => c.module).join(','));
status.setAttribute('data-points', points.join(','));
status.setAttribute('data-best', bests.join(','));
status.setAttribute('data-hit', hits.join(','));
status.setAttribute('data-drawn', String(drawn));
status.setAttribute('data-neurons', neurons.join(','));
</script>
</body></html>
"##;
