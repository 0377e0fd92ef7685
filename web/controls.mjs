/* controls.mjs — the scene form: one control per field of the table (its
 * range, choices and help from params.mjs), grouped and labelled as the
 * page lays them out, sliders, the size picker, which fields show for the
 * chosen method; and `values`, the scene as typed, with setValue and
 * setView the only ways to change it.
 * Must not: render or fetch (it calls the `changed` hook it is built with);
 * hold a range or default of its own (slider spans are page layout).
 */
import { $, el, idOf } from './dom.mjs';
import { params, integrators, followingTau, tauFollows, fitsFrame } from './params.mjs';
import { DERIVED, fmt, viewDigits, wrap180 } from './view.mjs';
import { fieldError } from './problems.mjs';

/* path -> text as typed (the `--set` form). */
export const values = {};
export const num = path => Number(values[path]);

/* How the controls are grouped and labelled; ranges, choices and help come
 * from the table. A row of the table not named here (a field added to the
 * service later) still gets a control, under "More fields". A slider spans
 * the field's own range unless the row narrows it (lo, hi); `per: 'rg'`
 * measures it in units of rg. */
const LAYOUT = [
  { id: 'g-hole', legend: 'Black hole and observer', rows: [
    ['rg', 'Schwarzschild radius'],
    ['observer.r', 'Distance r', { slider: 'log', lo: 1.02, hi: 1000, per: 'rg' }],
    ['observer.theta', 'Colatitude θ', { slider: 'lin' }],
    ['observer.phi', 'Longitude φ', { slider: 'lin', lo: -180, hi: 180 }],
    ['observer.motion', 'Motion'],
    ['observer.velocity', 'Velocity [vx, vy, vz] (c)'],
  ] },
  { id: 'g-view', legend: 'Where the camera looks', rows: [
    ['view.yaw', 'Yaw', { slider: 'lin' }],
    ['view.pitch', 'Pitch', { slider: 'lin' }],
    ['view.roll', 'Roll', { slider: 'lin' }],
    ['camera.fov', 'Field of view', { slider: 'log', lo: 0.01 }],
  ] },
  { id: 'g-image', legend: 'Image', rows: [
    ['camera.width', 'Width'],
    ['camera.height', 'Height'],
    ['camera.samples', 'Samples per side'],
    ['output', 'Output'],
    ['mode', 'Mode'],
    ['table_tolerance', 'Table tolerance'],
  ] },
  { id: 'g-sky', legend: 'Sky', rows: [
    ['sky.kind', 'Sky'],
    ['sky.image', 'Stored sky'],
    ['sky.radius', 'Sky radius'],
    ['sky.temperature', 'Uniform sky temperature'],
  ] },
  { id: 'g-integrator', legend: 'Integrator', rows: [
    ['integrator.method', 'Method'],
    ['integrator.frame', 'Frame'],
    ['integrator.step', 'Step policy'],
    ['integrator.tau', 'Step τ'],
    ['integrator.tolerance', 'Tolerance'],
  ], advanced: [
    ['integrator.iteration_tolerance', 'Iteration tolerance'],
    ['integrator.max_iterations', 'Max iterations'],
    ['integrator.max_steps', 'Max steps per ray'],
  ] },
];
const SIZES = [[320, 180], [480, 270], [640, 360], [960, 540], [1280, 720], [512, 512], [1024, 1024]];

const sliderOf = {};    // path -> {input, map, per}
let changed = () => {}; // changed(delay): a control changed the scene; render after `delay` ms
const listeners = [];   // called after every setValue

/* Calls fn() after every change of `values` (other panels follow the scene). */
export function onValues(fn) { listeners.push(fn); }

function rangeText(info) {
  if (info.type === 'enum') return '';
  if (info.type === 'string') return info.max ? `at most ${info.max} characters` : '';
  if (info.min === undefined && info.max === undefined) return '';
  const lo = info.min === undefined ? '−∞' : String(info.min), hi = info.max === undefined ? '∞' : String(info.max);
  return `${info.exclusiveMin ? '(' : '['}${lo}, ${hi}]`;
}

/* The scale of a field measured per rg (1 without a hole). */
const perOf = s => (s.per === 'rg' ? Math.max(Number(values.rg) || 1, 1e-9) : 1);

function sliderFor(path, info, label, id, opts) {
  const lo = opts.lo ?? info.min, hi = opts.hi ?? info.max;
  const map = opts.slider === 'log'
    ? { to: x => (Math.log(x) - Math.log(lo)) / (Math.log(hi) - Math.log(lo)), from: s => Math.exp(Math.log(lo) + s * (Math.log(hi) - Math.log(lo))) }
    : { to: x => (x - lo) / (hi - lo), from: s => lo + s * (hi - lo) };
  const slider = el('input', { type: 'range', min: '0', max: '1000', step: '1', class: 'slider',
    'aria-label': `${label} (slider)`, 'aria-describedby': id + '-help' });
  const s = { input: slider, map, per: opts.per };
  slider.addEventListener('input', () => {
    const x = map.from(Number(slider.value) / 1000) * perOf(s);
    setValue(path, fmt(x, x < 10 ? 3 : 4), 'slider');
    changed(200);
  });
  sliderOf[path] = s;
  return slider;
}

function buildField(path, label, opts = {}) {
  const info = params.get(path);
  if (!info) return null;
  const id = idOf(path);
  /* Lengths share one unit (rg's, when rg = 1): no suffix for them. */
  const unitText = info.unit && info.unit !== 'length' ? info.unit.replace(/^deg$/, '°') : '';
  const help = el('span', { class: 'help', id: id + '-help' },
    el('code', { text: info.page ? 'page control' : path }), ' — ',
    [info.help, rangeText(info) && `Allowed: ${rangeText(info)}.`].filter(Boolean).join(' '));
  const err = el('span', { class: 'error', id: id + '-error', role: 'alert' });
  const wrap = el('div', { class: 'field', 'data-path': path });
  wrap.append(el('label', { for: id, title: info.page ? label : path }, el('span', { class: 'name', text: label })));
  let input;
  const described = `${id}-help ${id}-error`;
  if (info.type === 'enum') {
    input = el('select', { id, name: path, 'aria-describedby': described });
    fillChoices(input, info.choices, path);
    input.addEventListener('change', () => { setValue(path, input.value, 'select'); changed(0); });
  } else {
    const numeric = info.type === 'number' || info.type === 'integer';
    const nullableNum = info.type === 'number' && info.nullable;
    input = el('input', {
      id, name: path, type: numeric && !nullableNum ? 'number' : 'text',
      step: info.type === 'integer' ? '1' : (numeric ? 'any' : undefined),
      inputmode: numeric ? 'decimal' : undefined,
      placeholder: nullableNum ? 'inf' : undefined,
      min: numeric && !nullableNum && info.min !== undefined && !info.exclusiveMin ? String(info.min) : undefined,
      max: numeric && !nullableNum && info.max !== undefined ? String(info.max) : undefined,
      autocomplete: 'off', spellcheck: 'false', 'aria-describedby': described,
    });
    input.addEventListener('input', () => {
      if (input.validity && input.validity.badInput) { fieldError(path, `${label}: type a number.`); return; }
      fieldError(path, '');
      setValue(path, input.value, 'input');
      changed(450);
    });
    input.addEventListener('keydown', e => { if (e.key === 'Enter') { e.preventDefault(); changed(0); } });
  }
  const row = el('div', { class: 'inputs' }, input);
  if (unitText || opts.slider) row.append(el('span', { class: 'unit', text: unitText }));
  if (opts.slider) {
    row.prepend(sliderFor(path, info, label, id, opts));
    row.classList.add('with-slider');
  }
  wrap.append(row, help, err);
  return wrap;
}

function fillChoices(select, choices, path) {
  const keep = values[path];
  select.replaceChildren();
  for (const c of choices) {
    const m = path === 'integrator.method' && integrators.get(c);
    const text = m && m.summary ? `${c} — ${m.summary}` : c;
    select.append(el('option', { value: c, text: text.length > 70 ? text.slice(0, 68) + '…' : text }));
  }
  if (keep !== undefined) select.value = keep;
}

function sizePicker() {
  const sel = el('select', { id: 'size-preset', 'aria-label': 'Image size preset' });
  sel.append(el('option', { value: '', text: 'Choose a size…' }));
  for (const [w, h] of SIZES) sel.append(el('option', { value: `${w}x${h}`, text: `${w} × ${h}` }));
  sel.addEventListener('change', () => {
    if (!sel.value) return;
    const [w, h] = sel.value.split('x');
    setValue('camera.width', w); setValue('camera.height', h);
    sel.value = '';
    changed(0);
  });
  return el('div', { class: 'field' }, el('label', { for: 'size-preset' }, el('span', { class: 'name', text: 'Size' })), el('div', { class: 'inputs' }, sel));
}

/* Builds the form from `params`. hooks.changed(delay) is called when a
 * control changes the scene; hooks.extras maps a group's id to a node
 * appended to it (the sky upload). */
export function buildControls(hooks) {
  changed = hooks.changed;
  const extras = hooks.extras || {};
  const form = $('#controls');
  form.replaceChildren();
  const placed = new Set();
  const fieldsOf = (rows, into) => {
    let count = 0;
    for (const [path, label, opts] of rows) {
      const f = buildField(path, label, opts);
      placed.add(path);
      if (f) { into.append(f); count++; }
    }
    return count;
  };
  for (const g of LAYOUT) {
    const fs = el('fieldset', { id: g.id }, el('legend', { text: g.legend }));
    let count = fieldsOf(g.rows, fs);
    if (g.id === 'g-image') fs.insertBefore(sizePicker(), fs.querySelector('.field'));
    if (extras[g.id]) { fs.append(extras[g.id]); count++; }
    if (g.id === 'g-view') fs.append(el('p', { class: 'help', text: 'Yaw and pitch turn the camera away from the hole; the page sends them as camera.forward and camera.up.' }));
    if (g.advanced) {
      const det = el('details', { class: 'advanced' }, el('summary', { text: 'Advanced' }));
      fieldsOf(g.advanced, det);
      fs.append(det);
    }
    if (count) form.append(fs);
  }
  const rest = [...params.keys()].filter(p => !placed.has(p) && !DERIVED.has(p) && !params.get(p).page);
  if (rest.length) {
    const fs = el('fieldset', { id: 'g-more' }, el('legend', { text: 'More fields' }));
    for (const p of rest) fs.append(buildField(p, p.split('.').pop().replace(/_/g, ' ')));
    form.append(fs);
  }
  form.addEventListener('submit', e => { e.preventDefault(); changed(0); });
}

/* Sets field `path` to `text` and shows it in its control (unless the
 * change came from that control: from = 'input', 'select' or 'slider'). A τ
 * that followed rg keeps following it. */
export function setValue(path, text, from) {
  const followed = path === 'rg' && tauFollows(values);
  values[path] = text === undefined || text === null ? '' : String(text);
  if (followed && Number.isFinite(followingTau(values.rg))) setValue('integrator.tau', fmt(followingTau(values.rg), 12), 'rg');
  const input = document.getElementById(idOf(path));
  if (input && from !== 'input' && from !== 'select') {
    if (input.tagName === 'SELECT' && ![...input.options].some(o => o.value === values[path]) && values[path] !== '')
      input.append(el('option', { value: values[path], text: values[path] }));
    input.value = values[path];
  }
  const s = sliderOf[path];
  if (s && from !== 'slider') {
    const x = Number(values[path]) / perOf(s);
    if (Number.isFinite(x) && x > 0 || !s.per) s.input.value = String(Math.round(1000 * Math.max(0, Math.min(1, s.map.to(x)))) || 0);
  }
  if (path === 'rg') for (const [p, o] of Object.entries(sliderOf)) if (o.per === 'rg') setValue(p, values[p], 'rg');
  applyVisibility();
  for (const fn of listeners) fn();
}

/* Sets view fields (view.*, camera.fov) given as numbers, rounded to the
 * digits the zoom needs and yaw and roll wrapped to (−180, 180]. */
export function setView(o) {
  const next = Object.assign({}, values);
  for (const [k, x] of Object.entries(o)) if (x !== undefined) next[k] = x;
  for (const [k, x] of Object.entries(o)) {
    if (x === undefined) continue;
    const d = k === 'camera.fov' ? 10 : viewDigits(next);
    setValue(k, typeof x === 'number' ? fmt(k === 'view.yaw' || k === 'view.roll' ? wrap180(x) : x, d) : x);
  }
}

/* Shows the fields that matter for the chosen sky, mode and method. */
function applyVisibility() {
  const show = (path, on) => {
    const f = document.querySelector(`.field[data-path="${path}"]`);
    if (f) f.hidden = !on;
  };
  const m = integrators.get(values['integrator.method']) || {};
  show('sky.image', values['sky.kind'] === 'image');
  show('integrator.tolerance', !!m.adaptive);
  show('integrator.iteration_tolerance', !!m.implicit);
  show('integrator.max_iterations', !!m.implicit);
  show('table_tolerance', values.mode === 'table');
  const tau = document.querySelector('.field[data-path="integrator.tau"] .name');
  if (tau) tau.textContent = m.adaptive ? 'First step τ' : (values['integrator.step'] === 'hybrid' ? 'Base step τ' : 'Step τ');
  const frame = document.getElementById(idOf('integrator.frame'));
  if (frame) for (const o of frame.options) o.disabled = !fitsFrame(values['integrator.method'], o.value);
}
