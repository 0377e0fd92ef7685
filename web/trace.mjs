/* trace.mjs — the "One ray" panel: the methods to compare (every method of
 * the registry, those that cannot integrate in the scene's frame turned
 * off), tracing one pixel of the image on screen with them (POST
 * /v1/trace), its marker, the table of what each method found (the error
 * against the registry's closed-form method) and the two plots.
 * Owns the last trace and the plots' zoom.
 */
import { $, el } from './dom.mjs';
import { integrators, fitsFrame, limits } from './params.mjs';
import { values } from './controls.mjs';
import { angleBetween, sceneJson } from './view.mjs';
import { problemOf, problemText, showProblem } from './problems.mjs';
import { displayed } from './render.mjs';
import { colourOf, drawH, drawPath, fmtNum } from './plots.mjs';

/* States per ray asked for the plots (at most the server's max-trace-states). */
const PLOT_STATES = 500;

let lastTrace = null;    // {p, values}: the pixel traced last, to trace again
let lastResults = null;  // {ok, v}: what the plots show
let traceCtl = null;
let pathNear = false;

/* One checkbox per method of the registry; those in `pick` checked. */
export function buildTraceMethods(pick) {
  const fs = $('#trace-methods');
  fs.querySelectorAll('label').forEach(l => l.remove());
  for (const n of integrators.keys()) {
    const id = 'tm-' + n.replace(/[^a-zA-Z0-9]+/g, '-');
    const cb = el('input', { type: 'checkbox', id, value: n, checked: pick.has(n) });
    cb.addEventListener('change', () => { if (lastTrace) tracePixel(lastTrace.p, lastTrace.values); });
    fs.append(el('label', { for: id, class: 'chip' }, cb, el('span', { class: 'swatch', style: `background:${colourOf(n)}` }), n));
  }
  refreshTraceMethods();
}

/* Turns off the methods that cannot integrate in the scene's frame. */
export function refreshTraceMethods() {
  const fr = values['integrator.frame'];
  for (const cb of document.querySelectorAll('#trace-methods input')) {
    const ok = fitsFrame(cb.value, fr);
    const m = integrators.get(cb.value);
    cb.disabled = !ok;
    cb.parentElement.title = ok ? (m && m.summary) || '' : `${cb.value} does not integrate in the ${fr} frame`;
  }
}

/* The "Near the hole" / "Whole ray" toggle of the path plot. */
export function setupTrace() {
  $('#path-zoom').addEventListener('click', e => {
    pathNear = !pathNear;
    e.currentTarget.setAttribute('aria-pressed', String(pathNear));
    e.currentTarget.textContent = pathNear ? 'Whole ray' : 'Near the hole';
    if (lastResults) drawPath($('#path-plot'), lastResults.ok, lastResults.v, pathNear);
  });
}

function placeMarker(i, j, W, H) {
  const m = $('#marker');
  m.style.left = `${(i + 0.5) / W * 100}%`;
  m.style.top = `${(j + 0.5) / H * 100}%`;
  m.hidden = false;
}

/* Traces image point p = {px, py} of the scene `v` (default: the one on screen). */
export async function tracePixel(p, v) {
  v = v || (displayed ? displayed.values : values);
  const W = Number(v['camera.width']), H = Number(v['camera.height']);
  const i = Math.max(0, Math.min(W - 1, Math.floor(p.px))), j = Math.max(0, Math.min(H - 1, Math.floor(p.py)));
  lastTrace = { p, values: v };
  placeMarker(i, j, W, H);
  /* Every method must integrate in the scene's frame, or the service refuses the whole trace. */
  const methods = [...document.querySelectorAll('#trace-methods input:checked')].map(c => c.value)
    .filter(n => fitsFrame(n, v['integrator.frame']));
  if (!methods.includes(v['integrator.method'])) methods.unshift(v['integrator.method']);
  const body = Object.assign(sceneJson(v), { pixel: [i, j], methods, states: Math.min(PLOT_STATES, limits.get('max-trace-states') ?? PLOT_STATES) });
  if (traceCtl) traceCtl.abort();
  traceCtl = new AbortController();
  $('#trace-empty').hidden = true;
  $('#trace-body').hidden = false;
  $('#trace-summary').textContent = `Tracing the ray through pixel (${i}, ${j})…`;
  $('#trace-panel').setAttribute('aria-busy', 'true');
  try {
    const res = await fetch('v1/trace', { method: 'POST', headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify(body), signal: traceCtl.signal });
    if (!res.ok) {
      const prob = await problemOf(res);
      $('#trace-summary').textContent = `The trace was refused: ${problemText(prob)}`;
      if (prob.field && prob.field !== 'methods' && prob.field !== 'pixel') showProblem(prob, 'Trace');
      return;
    }
    showTrace((await res.json()).results, i, j, v);
  } catch (e) {
    if (e.name !== 'AbortError') $('#trace-summary').textContent = `The trace failed: ${e.message}`;
  } finally {
    $('#trace-panel').setAttribute('aria-busy', 'false');
  }
}

const TRACE_ROWS = [
  ['status', 'Fate'], ['reason', 'Why it stopped'], ['sky', 'Sky point θ, φ (°)'], ['swept', 'Swept angle (°)'],
  ['order', 'Image order'], ['b', 'Impact parameter b'], ['delta', 'δ = b/b_c − 1'], ['steps', 'Steps'],
  ['evaluations', 'Evaluations'], ['iterations', 'Iterations'], ['rejected', 'Rejected steps'],
  ['h_max', 'max |H|'], ['h_final', 'final H'], ['r_min', 'Closest approach r_min'], ['error', 'Error vs'],
  ['error_estimate', 'Error estimate (rad)'],
  ['mode', 'Traced in mode'], ['table_error', 'Table error estimate'],
  ['direction', 'Direction, camera frame'], ['static_direction', 'Direction, static frame'], ['doppler', 'Doppler D'],
];

function showTrace(results, i, j, v) {
  const ok = results.filter(r => r && !r.detail && r.status);
  const main = ok[0];
  /* The reference: a closed-form method of the registry, when one was traced. */
  const ref = ok.find(r => integrators.get(r.method) && integrators.get(r.method).closed_form);
  const fate = main ? `${main.status}${main.reason ? ` (${main.reason})` : ''}` : 'no result';
  const order = main && main.order !== null && main.order !== undefined ? `, image order ${main.order}` : '';
  $('#trace-summary').textContent = `Pixel (${i}, ${j}): ${fate}${order}` +
    (main && main.sky ? `, reaching the sky at θ = ${fmtNum(main.sky.theta)}°, φ = ${fmtNum(main.sky.phi)}°` : '') +
    (main && main.swept !== null ? ` after sweeping ${fmtNum(main.swept)}°.` : '.');
  const thead = $('#trace-table thead'), tbody = $('#trace-table tbody');
  thead.replaceChildren(el('tr', {}, el('th', { scope: 'col', text: 'Method' }),
    ...results.map(r => el('th', { scope: 'col' }, el('span', { class: 'swatch', style: `background:${colourOf(r.method)}` }), ' ', r.method || r.title || '?'))));
  tbody.replaceChildren();
  for (const [key, label] of TRACE_ROWS) {
    const cells = results.map(r => {
      if (!r || r.detail) return key === 'status' ? (r && (r.detail || r.title)) || '—' : '';
      if (key === 'sky') return r.sky ? `${fmtNum(r.sky.theta)}, ${fmtNum(r.sky.phi)}` : '—';
      if (key === 'error') {
        if (!ref || r === ref || !r.sky || !ref.sky || !r.sky.direction || !ref.sky.direction) return '—';
        return fmtNum(angleBetween(r.sky.direction, ref.sky.direction));
      }
      if (Array.isArray(r[key])) return r[key].map(fmtNum).join(', ');
      return fmtNum(r[key]);
    });
    if (key === 'error' && !ref) continue;
    if ((key === 'mode' || key === 'table_error') && results.every(r => !r || r[key] === undefined || r[key] === null)) continue;
    const name = key === 'error' ? `${label} ${ref.method} (°)` : label;
    tbody.append(el('tr', {}, el('th', { scope: 'row', text: name }), ...cells.map(c => el('td', { text: c }))));
  }
  lastResults = { ok, v };
  drawPath($('#path-plot'), ok, v, pathNear);
  drawH($('#h-plot'), ok);
}
