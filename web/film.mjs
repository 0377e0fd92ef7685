/* film.mjs — the Film panel: a film of the scene on screen as an animated
 * WebP an <img> plays. Its fields (animation.path, frames, fps, quality)
 * and their ranges, choices and defaults come from the query parameters of
 * GET /v1/animation.webp in /openapi.json; presets "Orbit at 6 rg", "Falling
 * in" and "Endless zoom" set the scene and the film together. A film the
 * service answers at once is fetched from /v1/animation.webp (and its
 * canonical URL offered as an <img> snippet); one over its limits is made
 * as a job, with its progress, and offered for download (an <img> cannot
 * follow a job). Owns the panel's state and nothing of the scene.
 */
import { $, el, idOf } from './dom.mjs';
import { params } from './params.mjs';
import { setValue, values } from './controls.mjs';
import { queryOf, queryString, sceneJson } from './view.mjs';
import { scheduleRender } from './render.mjs';

/* path -> {type, min, max, choices, def, help}: the film's own fields. */
export const filmParams = new Map();

const SHOWN = ['animation.path', 'animation.frames', 'animation.fps', 'animation.quality'];

/* The film's fields from an /openapi.json document (the scene's are in params.mjs). */
export function loadFilmParams(doc) {
  filmParams.clear();
  const op = doc && doc.paths && doc.paths['/v1/animation.webp'] && doc.paths['/v1/animation.webp'].get;
  for (const p of (op && op.parameters) || []) {
    if (!p.name.startsWith('animation.')) continue;
    const s = p.schema || {};
    filmParams.set(p.name, {
      type: Array.isArray(s.enum) ? 'enum' : [].concat(s.type).find(t => t !== 'null'),
      choices: s.enum, min: s.minimum, max: s.maximum, def: s.default === undefined ? '' : String(s.default),
      help: (p.description || '').replace(/\s*Unit: [^.]+\.\s*$/, ''),
    });
  }
}

/* The presets: the scene's values they set, and the film's. */
const PRESETS = {
  orbit: { label: 'Orbit at 6 rg', scene: { 'observer.r': '6', 'observer.theta': '90' },
           film: { 'animation.path': 'orbit' } },
  fall: { label: 'Falling in', scene: { 'observer.r': '20' }, film: { 'animation.path': 'infall' } },
  zoom: { label: 'Endless zoom', scene: {}, film: { 'animation.path': 'zoom' } },
};

let objectUrl = null;
let running = null; /* the AbortController of the film being made */

function filmValues() {
  const out = {};
  for (const p of SHOWN) if ($(`#${idOf(p)}`)) out[p] = $(`#${idOf(p)}`).value.trim();
  return out;
}

/* The film's query: the scene's canonical one, then the film fields not at their defaults. */
function filmQuery() {
  const f = filmValues();
  const film = Object.entries(f).filter(([p, t]) => t !== '' && t !== filmParams.get(p).def);
  const scene = queryOf(values);
  return [scene, queryString(film)].filter(Boolean).join('&');
}

function show(text) { $('#film-status').textContent = text; }

async function problemText(res) {
  try {
    const p = await res.json();
    return p.detail || p.title || `HTTP ${res.status}`;
  } catch { return `HTTP ${res.status}`; }
}

function showFilm(blob, canonical) {
  const img = $('#film-view');
  if (objectUrl) URL.revokeObjectURL(objectUrl);
  objectUrl = URL.createObjectURL(blob);
  img.src = objectUrl;
  img.hidden = false;
  const a = $('#film-download');
  a.href = objectUrl;
  a.hidden = false;
  const snippet = $('#film-embed');
  if (canonical) {
    const url = new URL(canonical, location.href).href;
    snippet.value = `<img src="${url}" alt="A film of the black hole" style="width: 100%; height: auto">`;
    snippet.hidden = false;
  } else {
    snippet.value = '';
    snippet.hidden = true;
  }
}

/* Too long to answer at once: a job, its progress, then its WebP. */
async function filmJob(signal) {
  const body = sceneJson(values);
  body.animation = {};
  for (const [p, t] of Object.entries(filmValues())) {
    const info = filmParams.get(p);
    if (t === '' || t === info.def) continue;
    body.animation[p.slice('animation.'.length)] = info.type === 'integer' ? Number(t) : t;
  }
  const res = await fetch('v1/jobs', { method: 'POST', headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(body), signal });
  if (!res.ok) return show(`The film was refused: ${await problemText(res)}`);
  let job = await res.json();
  while (job.state !== 'done') {
    if (job.state === 'failed') return show(`The film failed: ${(job.error && job.error.detail) || ''}`);
    const p = Number(job.progress);
    $('#film-progress').hidden = false;
    $('#film-progress').value = Number.isFinite(p) ? p : 0;
    show(job.state === 'queued' ? 'Queued…' : `Rendering frame by frame… ${Math.round(100 * p)} %`);
    await new Promise(ok => setTimeout(ok, 400));
    job = await (await fetch(job.url, { signal })).json();
  }
  const img = await fetch(job.image_url, { signal });
  if (!img.ok) return show(`The film could not be fetched: ${await problemText(img)}`);
  showFilm(await img.blob(), null);
  fetch(job.url, { method: 'DELETE' }).catch(() => {});
  show(`Made as a job (${job.frames} frames): too long for an <img> to ask for, so download it and host the file.`);
}

async function makeFilm() {
  if (running) running.abort();
  const ctl = new AbortController();
  running = ctl;
  $('#film-progress').hidden = true;
  show('Rendering the film…');
  try {
    const res = await fetch(`v1/animation.webp?${filmQuery()}`, { signal: ctl.signal });
    if (res.ok) {
      showFilm(await res.blob(), res.headers.get('content-location'));
      show('An <img> plays this URL as it is: copy the snippet below.');
      return;
    }
    const text = await problemText(res.clone());
    let limit = null;
    try { limit = (await res.json()).limit; } catch { /* not a problem body */ }
    if (res.status === 422 && limit) {
      show(`${text} Making it as a job instead…`);
      return await filmJob(ctl.signal);
    }
    show(`The film was refused: ${text}`);
  } catch (e) {
    if (e.name !== 'AbortError') show(`The film failed: ${e.message}`);
  } finally {
    if (running === ctl) running = null;
  }
}

function applyFilmPreset(name) {
  const pr = PRESETS[name];
  for (const [p, t] of Object.entries(pr.scene)) if (params.has(p)) setValue(p, t);
  for (const [p, info] of filmParams) if ($(`#${idOf(p)}`)) $(`#${idOf(p)}`).value = info.def;
  for (const [p, t] of Object.entries(pr.film)) if ($(`#${idOf(p)}`)) $(`#${idOf(p)}`).value = t;
  scheduleRender(0);
  makeFilm();
}

/* Builds the panel's fields from filmParams and wires it; hides the panel
 * if the service publishes no films. */
export function setupFilm() {
  const panel = $('#film');
  if (!panel) return;
  if (!filmParams.size) { panel.hidden = true; return; }
  const fields = $('#film-fields');
  for (const p of SHOWN) {
    const info = filmParams.get(p);
    if (!info) continue;
    const id = idOf(p), label = p.slice('animation.'.length);
    const input = info.type === 'enum'
      ? el('select', { id, title: info.help }, ...info.choices.map(c => el('option', { value: c, text: c })))
      : el('input', { id, type: 'number', min: info.min, max: info.max, step: 1, title: info.help });
    input.value = info.def;
    fields.append(el('label', { for: id, text: label }), input);
  }
  const presets = $('#film-presets');
  for (const [name, pr] of Object.entries(PRESETS))
    presets.append(el('button', { type: 'button', class: 'quiet small', 'data-film-preset': name, text: pr.label,
                                  onclick: () => applyFilmPreset(name) }));
  $('#film-make').addEventListener('click', makeFilm);
}
