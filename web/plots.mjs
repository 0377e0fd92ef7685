/* plots.mjs — the trace panel's drawings on canvas: the ray in its orbit
 * plane (horizon, photon sphere, the eye, the disk and where the ray
 * crosses its plane) and |H| along it on a log axis,
 * one colour per method (by its place in the registry), and the number
 * format of the panel.
 * Must not: fetch, or read the page's state (it draws what it is given).
 */
import { integrators } from './params.mjs';
import { RAD } from './view.mjs';

/* One colour per method of the registry, in its order: eleven from the
 * Okabe-Ito and Paul Tol sets, chosen so that every pair stays apart (CIE
 * ΔE ≥ 10) for normal vision and under protanopia, deuteranopia and
 * tritanopia (Machado et al. 2009), and bright on the dark plots. A
 * registry longer than the list draws the later methods dashed. */
const METHOD_COLOURS = ['#999933', '#ffaabb', '#ddcc77', '#ee3377', '#56b4e9', '#cc79a7', '#dddddd', '#d55e00',
  '#bbcc33', '#ee8866', '#99ddff'];
const placeOf = name => Math.max(0, [...integrators.keys()].indexOf(name));
export const colourOf = name => METHOD_COLOURS[placeOf(name) % METHOD_COLOURS.length];
const dashOf = name => (placeOf(name) >= METHOD_COLOURS.length ? [6, 3] : []);

/* A trace value for a person: integers grouped, others to 6 digits. */
export const fmtNum = x => {
  if (x === null || x === undefined) return '—';
  if (typeof x !== 'number') return String(x);
  if (Number.isInteger(x)) return x.toLocaleString('en-US');
  const a = Math.abs(x);
  return a !== 0 && (a < 1e-3 || a >= 1e6) ? x.toExponential(2) : x.toPrecision(6).replace(/\.?0+$/, '');
};

/* A length for a person: in units of rg (the hole's size) when there is a
 * hole, as the scene gives it in flat space. */
export const fmtLength = (x, rg) => (x === null || x === undefined ? '—' :
  Number(rg) > 0 ? `${fmtNum(x / Number(rg))} rg` : fmtNum(x));

/* 1, 2 or 5 times a power of ten near x. */
function niceStep(x) {
  const p = 10 ** Math.floor(Math.log10(x)), m = x / p;
  return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

function setupCanvas(c) {
  const dpr = window.devicePixelRatio || 1;
  const w = c.clientWidth || c.width, h = c.clientHeight || c.height;
  c.width = Math.round(w * dpr); c.height = Math.round(h * dpr);
  const g = c.getContext('2d');
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  g.clearRect(0, 0, w, h);
  return { g, w, h };
}

/* The ray in its orbit plane: x = r cos(angle), y = r sin(angle), with the
 * angle measured from the eye's radial direction (so the eye is on +x).
 * `near`: the 4 rg around the hole instead of the whole ray. */
export function drawPath(canvas, results, v, near) {
  const { g, w, h } = setupCanvas(canvas);
  const rg = Number(v.rg) || 0, r0 = Number(v['observer.r']);
  let rmax = 0;
  for (const r of results) for (const s of r.states || []) if (Number.isFinite(s.r)) rmax = Math.max(rmax, s.r);
  /* The whole ray (up to 2.2 r0), or the 4 rg around the hole where rays wind. */
  const R = near && rg > 0 ? 4 * rg : 1.12 * Math.max(Math.min(rmax || r0, 2.2 * r0), r0, 3 * rg);
  const k = Math.min(w, h) / (2 * R), cx = w / 2, cy = h / 2;
  const X = x => cx + x * k, Y = y => cy - y * k;
  g.fillStyle = '#05060a'; g.fillRect(0, 0, w, h);
  g.strokeStyle = 'rgba(255,255,255,0.07)'; g.lineWidth = 1;
  const grid = niceStep(R / 3);
  for (let q = grid; q < R * 1.5; q += grid) { g.beginPath(); g.arc(cx, cy, q * k, 0, 2 * Math.PI); g.stroke(); }
  if (rg > 0) {
    g.setLineDash([4, 4]); g.strokeStyle = 'rgba(255,200,120,0.6)';
    g.beginPath(); g.arc(cx, cy, 1.5 * rg * k, 0, 2 * Math.PI); g.stroke(); g.setLineDash([]);
    g.fillStyle = '#000'; g.strokeStyle = 'rgba(255,140,60,0.9)';
    g.beginPath(); g.arc(cx, cy, Math.max(1.5, rg * k), 0, 2 * Math.PI); g.fill(); g.stroke();
  }
  g.lineWidth = 1.6;
  for (const r of results) {
    const st = (r.states || []).filter(s => Number.isFinite(s.r) && Number.isFinite(s.angle));
    if (st.length < 2) continue;
    g.strokeStyle = colourOf(r.method); g.setLineDash(dashOf(r.method));
    g.beginPath();
    st.forEach((s, n) => { const a = s.angle * RAD; const x = X(s.r * Math.cos(a)), y = Y(s.r * Math.sin(a)); n ? g.lineTo(x, y) : g.moveTo(x, y); });
    g.stroke();
  }
  g.setLineDash([]);
  drawCrossings(g, results, v, X, Y);
  if (r0 < R) {
    g.fillStyle = '#fff';
    g.beginPath(); g.arc(X(r0), Y(0), 3.5, 0, 2 * Math.PI); g.fill();
    g.fillStyle = 'rgba(230,235,245,0.8)'; g.font = '12px system-ui, sans-serif';
    g.fillText('eye', X(r0) + 6, Y(0) - 6);
  }
  g.fillStyle = 'rgba(230,235,245,0.8)'; g.font = '12px system-ui, sans-serif';
  g.fillText(`rings every ${fmtNum(grid)} (rg = ${fmtNum(rg)})`, 8, h - 8);
}

/* Where each ray crosses the disk's plane (z = 0): the plane meets the
 * orbit plane along one line, so the disk's annulus shows as two segments
 * of it (drawn where a ray crossed); every crossing a ring in the method's
 * colour, filled when it is inside the annulus, and the crossing that
 * coloured the pixel (disk_hit) circled in white. */
export const DISK_COLOUR = '#ffbe6e';
function drawCrossings(g, results, v, X, Y) {
  const inner = Number(v['disk.inner']), outer = Number(v['disk.outer']);
  const all = results.flatMap(r => (r.crossings || []).map(c => ({ c, m: r.method })));
  if (!all.length) return;
  const at = (rr, psi) => [X(rr * Math.cos(psi * RAD)), Y(rr * Math.sin(psi * RAD))];
  if (inner > 0 && outer > inner) {
    const psi0 = all[0].c.psi;
    g.strokeStyle = DISK_COLOUR; g.lineWidth = 4; g.lineCap = 'round';
    for (const side of [0, 180]) {
      g.beginPath(); g.moveTo(...at(inner, psi0 + side)); g.lineTo(...at(outer, psi0 + side)); g.stroke();
    }
    g.lineCap = 'butt';
  }
  g.lineWidth = 1.5;
  for (const { c, m } of all) {
    const [x, y] = at(c.r, c.psi);
    g.strokeStyle = colourOf(m); g.fillStyle = colourOf(m);
    g.beginPath(); g.arc(x, y, 4.5, 0, 2 * Math.PI);
    if (c.inside) g.fill(); else g.stroke();
  }
  g.strokeStyle = '#fff'; g.lineWidth = 2;
  for (const r of results) {
    if (!r.disk_hit) continue;
    const [x, y] = at(r.disk_hit.r, r.disk_hit.psi);
    g.beginPath(); g.arc(x, y, 8, 0, 2 * Math.PI); g.stroke();
  }
}

/* |H| on a log axis against the step number, one line per method. */
export function drawH(canvas, results) {
  const { g, w, h } = setupCanvas(canvas);
  const L = 52, Rm = 10, T = 12, B = 34;
  g.fillStyle = '#05060a'; g.fillRect(0, 0, w, h);
  const series = results.map(r => ({ m: r.method, pts: (r.states || []).filter(s => Number.isFinite(s.H) && Number.isFinite(s.step)) }))
    .filter(s => s.pts.length > 1);
  if (!series.length) { g.fillStyle = '#9aa3b5'; g.font = '13px system-ui, sans-serif'; g.fillText('No states to plot.', L, h / 2); return; }
  const floor = 1e-18;
  let smax = 1, lo = Infinity, hi = -Infinity;
  for (const s of series) for (const p of s.pts) {
    smax = Math.max(smax, p.step);
    const y = Math.log10(Math.max(floor, Math.abs(p.H)));
    lo = Math.min(lo, y); hi = Math.max(hi, y);
  }
  lo = Math.floor(lo); hi = Math.max(lo + 1, Math.ceil(hi));
  const X = s => L + s / smax * (w - L - Rm), Y = y => T + (hi - y) / (hi - lo) * (h - T - B);
  g.strokeStyle = 'rgba(255,255,255,0.08)'; g.fillStyle = '#9aa3b5'; g.font = '11px system-ui, sans-serif'; g.lineWidth = 1;
  const every = Math.ceil((hi - lo) / 8);
  for (let d = lo; d <= hi; d += every) {
    g.beginPath(); g.moveTo(L, Y(d)); g.lineTo(w - Rm, Y(d)); g.stroke();
    g.fillText(`1e${d}`, 6, Y(d) + 4);
  }
  const xs = niceStep(smax / 5);
  for (let s = 0; s <= smax; s += xs) { g.fillText(fmtNum(s), X(s) - 8, h - B + 16); }
  g.fillText('step', w - Rm - 28, h - 6);
  g.lineWidth = 1.5;
  for (const s of series) {
    g.strokeStyle = colourOf(s.m); g.setLineDash(dashOf(s.m));
    g.beginPath();
    s.pts.forEach((p, n) => { const x = X(p.step), y = Y(Math.log10(Math.max(floor, Math.abs(p.H)))); n ? g.lineTo(x, y) : g.moveTo(x, y); });
    g.stroke();
  }
  g.setLineDash([]);
  let ly = T + 12;
  g.fillStyle = 'rgba(5,6,10,0.8)'; g.fillRect(w - Rm - 124, T + 1, 120, 15 * series.length + 6);
  for (const s of series) {
    g.fillStyle = colourOf(s.m); g.fillRect(w - Rm - 118, ly - 8, 10, 10);
    g.fillStyle = '#dde3ee'; g.fillText(s.m, w - Rm - 104, ly + 1); ly += 15;
  }
}
