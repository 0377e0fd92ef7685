/* controls.mjs — the scene form: one control per field of the table (its
 * range, choices and help from params.mjs), grouped and labelled as the
 * page lays them out, sliders, the size picker, which fields show for the
 * chosen method; and `values`, the scene as typed, with setValue and
 * setView the only ways to change it.
 * Must not: render or fetch (it calls the `changed` hook it is built with);
 * hold a range or default of its own (slider spans are page layout).
 */
import { $, el, idOf } from './dom.mjs';
import { params, integrators, following, follows, followers, followsField, fitsFrame } from './params.mjs';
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
    ['camera.exposure', 'Exposure'],
    ['mode', 'Mode'],
    ['table_tolerance', 'Table tolerance'],
  ] },
  { id: 'g-sky', legend: 'Sky', rows: [
    ['sky.kind', 'Sky'],
    ['sky.image', 'Stored sky'],
    ['sky.radius', 'Sky radius'],
    ['sky.temperature', 'Uniform sky temperature'],
  ] },
  { id: 'g-disk', legend: 'Accretion disk', rows: [
    ['disk.kind', 'Disk'],
    ['disk.inner', 'Inner radius'],
    ['disk.outer', 'Outer radius'],
    ['disk.emission', 'Light'],
    ['disk.temperature', 'Hottest temperature'],
    ['disk.opacity', 'Opacity'],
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

/* The unit beside a field: lengths in rg (the hole's size: "rg" when rg
 * is the unit, "= 40 rg" when it is not), degrees as °, others as the
 * table names them. */
function unitText(path, info) {
  if (info.unit !== 'length') return info.unit ? info.unit.replace(/^deg$/, '°') : '';
  const rg = Number(values.rg), x = Number(values[path]);
  if (path === 'rg') return 'length unit';
  if (!(rg > 0)) return '';
  if (rg === 1 || !Number.isFinite(x)) return 'rg';
  return `= ${Number((x / rg).toPrecision(4))} rg`;
}

/* A value as its box shows it: rounded to what it means (a view angle to a
 * thousandth of the field of view, other numbers to 6 digits); the scene
 * keeps every digit (`values`). */
function shownText(path, text) {
  const info = params.get(path), x = Number(text);
  if (!info || (info.type !== 'number' && info.type !== 'integer') || text === '' || !Number.isFinite(x)) return text;
  if (path.startsWith('view.')) {
    const fov = Math.abs(Number(values['camera.fov'])) || 1;
    const d = Math.max(0, Math.min(12, Math.ceil(-Math.log10(fov)) + 3));
    return String(Number(x.toFixed(d)));
  }
  const r = Number(x.toPrecision(6));
  return String(r).length < String(text).length ? String(r) : text;
}

/* Is `text` something field `info` can take? '' or an error for a person. */
function typedProblem(info, label, text) {
  const t = text.trim();
  if (info.type !== 'number' && info.type !== 'integer') return '';
  if (t === '') return info.nullable ? '' : `${label}: type a number (the default is ${info.def}).`;
  if (info.nullable && /^(inf|\+inf|infinity|null)$/i.test(t)) return '';
  if (!Number.isFinite(Number(t))) return `${label}: “${t}” is not a number.`;
  if (info.type === 'integer' && !Number.isInteger(Number(t))) return `${label}: type a whole number (got ${t}).`;
  return '';
}

function buildField(path, label, opts = {}) {
  const info = params.get(path);
  if (!info) return null;
  const id = idOf(path);
  const help = el('span', { class: 'help', id: id + '-help' },
    el('code', { text: info.page ? 'page control' : path }), ' — ',
    [info.help, rangeText(info) && `Allowed: ${rangeText(info)}.`].filter(Boolean).join(' '));
  const err = el('span', { class: 'error', id: id + '-error', role: 'alert' });
  const wrap = el('div', { class: 'field', 'data-path': path });
  /* The help shows while the field has focus, under the pointer, and on a tap of its "?". */
  /* Not a tab stop: the keyboard shows the help by focusing the field. */
  const more = el('button', { type: 'button', class: 'help-toggle', tabindex: '-1', 'aria-label': `About ${label}`, 'aria-expanded': 'false',
    'aria-controls': id + '-help', text: '?' });
  more.addEventListener('click', () => {
    const open = !wrap.classList.contains('help-open');
    wrap.classList.toggle('help-open', open);
    more.setAttribute('aria-expanded', String(open));
  });
  wrap.append(el('label', { for: id, title: info.page ? label : path }, el('span', { class: 'name', text: label }), more));
  let input;
  const described = `${id}-help ${id}-error`;
  if (info.type === 'enum') {
    input = el('select', { id, name: path, 'aria-describedby': described });
    fillChoices(input, info.choices, path);
    input.addEventListener('change', () => { setValue(path, input.value, 'select'); changed(0); });
  } else {
    /* Numbers are typed as text (inputmode decimal), so what was typed is
     * what is checked: "abc" is an error under the field, never a default. */
    const numeric = info.type === 'number' || info.type === 'integer';
    const nullableNum = info.type === 'number' && info.nullable;
    input = el('input', {
      id, name: path, type: 'text',
      inputmode: numeric ? (info.type === 'integer' ? 'numeric' : 'decimal') : undefined,
      placeholder: nullableNum ? 'inf' : undefined,
      min: numeric && !nullableNum && info.min !== undefined && !info.exclusiveMin ? String(info.min) : undefined,
      max: numeric && !nullableNum && info.max !== undefined ? String(info.max) : undefined,
      autocomplete: 'off', spellcheck: 'false', 'aria-describedby': described,
    });
    input.addEventListener('input', () => {
      const bad = typedProblem(info, label, input.value);
      if (bad) { fieldError(path, bad); return; }
      fieldError(path, '');
      setValue(path, input.value, 'input');
      changed(450);
    });
    input.addEventListener('keydown', e => { if (e.key === 'Enter') { e.preventDefault(); changed(0); } });
  }
  const row = el('div', { class: 'inputs' }, input);
  if (info.unit || opts.slider) row.append(el('span', { class: 'unit', id: id + '-unit', text: unitText(path, info) }));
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
    const label = params.get(path) && params.get(path).labels && params.get(path).labels[c];
    const text = label || (m && m.summary ? `${c} — ${m.summary}` : c);
    select.append(el('option', { value: c, text: text.length > 70 ? text.slice(0, 68) + '…' : text, title: m ? m.summary : undefined }));
  }
  if (keep !== undefined) select.value = keep;
}

/* The Size menu shows the image's size: one of its sizes, or "W × H" as typed. */
function showSize() {
  const sel = document.getElementById('size-preset');
  if (!sel) return;
  const v = `${values['camera.width']}x${values['camera.height']}`;
  const other = sel.querySelector('option[data-typed]');
  if (SIZES.some(([w, h]) => `${w}x${h}` === v)) { other.hidden = true; sel.value = v; return; }
  other.hidden = false;
  other.value = v;
  other.textContent = `${values['camera.width']} × ${values['camera.height']}`;
  sel.value = v;
}

function sizePicker() {
  const sel = el('select', { id: 'size-preset', 'aria-label': 'Image size' });
  for (const [w, h] of SIZES) sel.append(el('option', { value: `${w}x${h}`, text: `${w} × ${h}` }));
  sel.append(el('option', { value: '', 'data-typed': 'true', hidden: true }));
  sel.addEventListener('change', () => {
    const [w, h] = sel.value.split('x');
    if (!w || !h) return;
    setValue('camera.width', w); setValue('camera.height', h);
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
 * change came from that control: from = 'input', 'select' or 'slider'). A
 * field that followed rg by the table's rule (τ, the disk's radii) keeps
 * following it (τ the method too: each has its own step, the rule says). */
export function setValue(path, text, from) {
  const followed = followers().filter(p => followsField(p, path) && follows(p, values));
  values[path] = text === undefined || text === null ? '' : String(text);
  for (const p of followed) if (Number.isFinite(following(p, values))) setValue(p, fmt(following(p, values), 12), path);
  const input = document.getElementById(idOf(path));
  if (input && from !== 'input' && from !== 'select') {
    if (input.tagName === 'SELECT' && ![...input.options].some(o => o.value === values[path]) && values[path] !== '')
      input.append(el('option', { value: values[path], text: values[path] }));
    input.value = shownText(path, values[path]);
  }
  const s = sliderOf[path];
  if (s && from !== 'slider') {
    const x = Number(values[path]) / perOf(s);
    if (Number.isFinite(x) && x > 0 || !s.per) s.input.value = String(Math.round(1000 * Math.max(0, Math.min(1, s.map.to(x)))) || 0);
  }
  if (path === 'rg') for (const [p, o] of Object.entries(sliderOf)) if (o.per === 'rg') setValue(p, values[p], 'rg');
  if (path === 'camera.fov') for (const p of ['view.yaw', 'view.pitch', 'view.roll']) showRounded(p);
  applyVisibility();
  refreshUnits();
  if (path === 'camera.width' || path === 'camera.height') showSize();
  for (const fn of listeners) fn();
}

/* Re-shows field `path` rounded (the view's digits follow the field of view), unless it is being typed in. */
function showRounded(path) {
  const input = document.getElementById(idOf(path));
  if (input && document.activeElement !== input && values[path] !== undefined) input.value = shownText(path, values[path]);
}

/* The lengths' units follow rg. */
function refreshUnits() {
  for (const [path, info] of params) {
    if (info.unit !== 'length') continue;
    const u = document.getElementById(idOf(path) + '-unit');
    if (u) u.textContent = unitText(path, info);
  }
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
  const disk = values['disk.kind'] !== undefined && values['disk.kind'] !== 'none';
  for (const [p] of LAYOUT.find(g => g.id === 'g-disk').rows) if (p !== 'disk.kind') show(p, disk);
  const tau = document.querySelector('.field[data-path="integrator.tau"] .name');
  if (tau) tau.textContent = m.adaptive ? 'First step τ' : (values['integrator.step'] === 'hybrid' ? 'Base step τ' : 'Step τ');
  const frame = document.getElementById(idOf('integrator.frame'));
  if (frame) for (const o of frame.options) o.disabled = !fitsFrame(values['integrator.method'], o.value);
}
