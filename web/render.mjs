/* render.mjs — the image: a debounced render of `values` with stale requests
 * aborted, the choice between GET /v1/render.png and a job (POST /v1/jobs,
 * polled for progress, cancellable) made from the service's own estimate
 * (GET /v1/estimate), the busy overlay, the image on screen and what its
 * headers say it took, and the preview of a new view while it renders.
 * Owns `displayed` (the scene on screen), the render in flight and the pace
 * it has measured.
 * Must not: estimate a cost or know a limit (the service answers both).
 */
import { $, el } from './dom.mjs';
import { params, integrators, rayReasons, legends } from './params.mjs';
import { setValue, values } from './controls.mjs';
import { DERIVED, cameraOf, dot, queryOf, sceneJson } from './view.mjs';
import { clearErrors, problemOf, problemText, showMessage, showProblem } from './problems.mjs';
import { embedAlt, embedDiffers, showEmbed } from './embed.mjs';
import { captionOf } from './caption.mjs';
import { saveHash } from './hash.mjs';

/* {values, W, H} of the image on screen, or null before the first. */
export let displayed = null;

let current = null;   // the render in flight: {ctl, job, started}
const shownHooks = [];  // called with the values of each new image on screen

/* Calls fn(values) whenever a new image is on screen (the trace panel follows it). */
export function onShown(fn) { shownHooks.push(fn); }
let renderTimer = 0;
let objectUrl = null;

/* A render expected to take longer than this goes to /v1/jobs, with a
 * progress bar, instead of one request. */
const SLOW_SECONDS = 2;

/* Seconds per estimated ray-step, by the estimate's mode, measured from this
 * page's own renders (the render's duration from Server-Timing or the job,
 * over the estimate's cost). Unmeasured: no prediction. */
const pace = {};

/* Renders `values` after `delay` ms (a newer call replaces it); meanwhile
 * the address, the embed panel and the preview follow at once. */
export function scheduleRender(delay) {
  clearTimeout(renderTimer);
  saveHash();
  controlsChanged();
  applyPreview();
  renderTimer = setTimeout(render, delay);
}

/* The controls changed (or may have): the embed panel says whether they
 * differ from the image on screen. */
export function controlsChanged() {
  const same = displayed && queryOf(values) === queryOf(displayed.values);
  embedDiffers(same ? '' : 'The controls have changed: their view is being rendered.');
}

/* Aborts the render in flight, and DELETEs its job. */
export function cancelCurrent() {
  if (!current) return;
  current.ctl.abort();
  if (current.job) fetch(current.job, { method: 'DELETE' }).catch(() => {});
  current = null;
}

const stale = () => Object.assign(new Error('stale'), { name: 'AbortError' });

/* GET /v1/estimate of the scene: {mode, cost, admitted, limit, job: {admitted, limit}, …} or {problem}. */
async function estimateOf(v, token) {
  const q = queryOf(v);
  const res = await fetch('v1/estimate' + (q ? '?' + q : ''), { signal: token.ctl.signal });
  return res.ok ? res.json() : { problem: await problemOf(res) };
}

/* Seconds the render of estimate `est` should take: the service's own
 * figure when it gives one, else the pace measured for its mode; null if
 * neither is known. */
function predictSeconds(est) {
  if (Number.isFinite(est.seconds)) return est.seconds;
  return pace[est.mode] === undefined ? null : pace[est.mode] * est.cost;
}

function learnPace(est, result) {
  if (isCacheHit(result.headers)) return;
  const ms = serverTiming(result.headers) ?? result.renderMs;
  if (ms > 50 && est.cost > 0) pace[est.mode] = ms / 1000 / est.cost;
}

/* What the estimate says to do: a plain render when it is admitted and not
 * slow; a job when only a job is admitted, or the render would be slow; a
 * plain render too when neither is admitted, for its problem names the
 * field to change. */
function wantsJob(est) {
  if (!est.job.admitted) return false;
  return !est.admitted || predictSeconds(est) > SLOW_SECONDS;
}

async function render() {
  cancelCurrent();
  const v = Object.assign({}, values);
  const token = { ctl: new AbortController(), job: null, started: performance.now() };
  current = token;
  const busyTimer = setTimeout(() => token === current && !token.announced && showBusy(true, null, 'Rendering…'), 150);
  try {
    const est = await estimateOf(v, token);
    if (token !== current) return;
    let result;
    if (!est.problem) announce(est, v);
    if (est.problem) result = est; /* the scene itself is refused: the same problem a render gives */
    else if (wantsJob(est)) {
      const secs = predictSeconds(est);
      embedDiffers(est.admitted ? `The estimate (/v1/estimate) puts this view at ${fmtSeconds(secs)}, too slow for one request: it renders as a job.`
        : 'This view is over the service\'s budget for one request (/v1/estimate): it renders as a job.');
      result = await renderJob(v, token, predictSeconds(est));
      if (!result.problem && !est.admitted) result.tooCostlyForGet = true;
    } else {
      result = await renderDirect(v, token);
      /* Past the deadline (504): a job may take longer. */
      if (result.problem && result.problem.status === 504 && est.job.admitted) {
        showBusy(true, 0, 'That took too long for one request: rendering as a job…');
        result = await renderJob(v, token, null);
      }
    }
    if (token !== current) return;
    if (result.problem) {
      $('#view').style.transform = '';
      $('#view').classList.add('stale');
      showProblem(result.problem);
      embedDiffers(`The controls are not a scene the service renders: ${problemText(result.problem)}`);
      return;
    }
    learnPace(est, result);
    await showImage(result, v, (performance.now() - token.started) / 1000);
  } catch (e) {
    if (e.name === 'AbortError' || token !== current) return;
    showMessage(`The service could not be reached (${e.message}). Is symray serve running?`);
    embedDiffers('The service could not be reached for the changed controls.');
  } finally {
    clearTimeout(busyTimer);
    if (token === current) { showBusy(false); current = null; }
  }
}

/* Slow work is said before it starts: the estimate's seconds when over
 * SLOW_SECONDS, and that every pixel is traced when the service renders
 * direct what was asked in table mode (a diagnostic output). */
function announce(est, v) {
  const secs = predictSeconds(est);
  const traced = est.mode === 'direct' && v.mode !== 'direct';
  if (!(secs > SLOW_SECONDS) && !traced) return;
  const why = traced ? 'This output traces every pixel\'s ray (no deflection table)' : 'Every pixel is traced';
  const how = secs > SLOW_SECONDS ? `: the estimate (/v1/estimate) is about ${fmtSeconds(secs)}` : '';
  const size = est.admitted ? '' : '; over what one request may take, so it renders as a job';
  showBusy(true, 0, `${why}${how}${size}. Cancel keeps the image you have.`);
  current.announced = true;
}

/* A job's progress for a person: the percentage and the time left, from
 * the time so far (or the estimate before any progress). */
function progressText(p, started, estimate) {
  if (!Number.isFinite(p) || p <= 0)
    return `Rendering…${estimate > 0 ? ` about ${fmtSeconds(estimate)} by the estimate` : ''}`;
  const spent = (performance.now() - started) / 1000, left = spent * (1 - p) / p;
  return `Rendering… ${Math.round(p * 100)} % · about ${fmtSeconds(Math.max(0, left))} left`;
}

/* Cancel: the image, values and view on screen are the ones before the
 * change that was being rendered. */
export function restoreShown() {
  if (!displayed) return;
  for (const [p] of params) {
    const was = displayed.values[p];
    if (was !== undefined && String(values[p] ?? '') !== String(was)) setValue(p, was);
  }
  clearErrors();
  saveHash();
  controlsChanged();
  applyPreview();
}

/* GET /v1/render.png. A busy service (503, or 429: this client's renders
 * at the cap, e.g. while aborted ones wind down) says when to come back:
 * wait that long, up to three times, unless a newer render replaces this. */
async function renderDirect(v, token) {
  const q = queryOf(v);
  for (let attempt = 0; ; attempt++) {
    const res = await fetch('v1/render.png' + (q ? '?' + q : ''), { signal: token.ctl.signal });
    if (res.ok) return { blob: await res.blob(), headers: res.headers };
    const retry = Number(res.headers.get('Retry-After'));
    if ((res.status === 503 || res.status === 429) && retry > 0 && attempt < 3) {
      await res.body?.cancel?.();
      showBusy(true, null, `The service is busy: trying again in ${retry} s…`);
      await new Promise(ok => setTimeout(ok, Math.min(retry, 5) * 1000));
      if (token !== current) throw stale();
      continue;
    }
    return { problem: await problemOf(res) };
  }
}

/* POST /v1/jobs, poll its url for state and progress, fetch its image_url
 * when done and DELETE it; a stale job is DELETEd by cancelCurrent. */
async function renderJob(v, token, estimate) {
  const res = await fetch('v1/jobs', { method: 'POST', headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify(sceneJson(v)), signal: token.ctl.signal });
  if (!res.ok) return { problem: await problemOf(res) };
  let job = await res.json();
  token.job = job.url;
  const started = performance.now();
  if (!token.announced) showBusy(true, 0, 'Queued…');
  while (job.state !== 'done') {
    if (job.state === 'failed') return { problem: job.error || { title: 'The job failed', detail: '' } };
    const p = Number(job.progress);
    if (job.state !== 'queued' || !token.announced)
      showBusy(true, Number.isFinite(p) ? p : null, job.state === 'queued' ? 'Queued…' : progressText(p, started, estimate));
    await new Promise(ok => setTimeout(ok, 250));
    if (token !== current) throw stale();
    const st = await fetch(job.url, { signal: token.ctl.signal });
    if (!st.ok) return { problem: await problemOf(st) };
    job = await st.json();
  }
  const img = await fetch(job.image_url, { signal: token.ctl.signal });
  if (!img.ok) return { problem: await problemOf(img) };
  const blob = await img.blob();
  fetch(job.url, { method: 'DELETE' }).catch(() => {}); /* we have the image: free the job's place */
  token.job = null;
  return { blob, headers: img.headers, renderMs: job.render_ms, canonical: job.canonical_url };
}

async function showImage(result, v, seconds) {
  const img = $('#view');
  const url = URL.createObjectURL(result.blob);
  const loaded = new Promise(ok => { img.onload = ok; img.onerror = ok; });
  img.src = url;
  await loaded;
  if (objectUrl) URL.revokeObjectURL(objectUrl);
  objectUrl = url;
  displayed = { values: v, W: Number(v['camera.width']), H: Number(v['camera.height']) };
  img.dataset.query = queryOf(v); /* which scene is on screen (the browser test reads it) */
  $('#viewport').style.aspectRatio = `${displayed.W} / ${displayed.H}`;
  clearErrors();
  applyPreview();
  const h = result.headers;
  /* What was rendered has an address: the service's, or (never reached: it
   * always sends one) the query of the values rendered. */
  const canon = h.get('Content-Location') || result.canonical || '/v1/render.png?' + queryOf(v);
  const caption = captionOf(v);
  showCaption(caption);
  showKey(v);
  showEmbed(canon, { W: displayed.W, H: displayed.H, alt: caption, bytesUrl: url, tooCostly: !!result.tooCostlyForGet });
  centreOrder(v);
  for (const fn of shownHooks) fn(v);
  const parts = [`${displayed.W} × ${displayed.H}`];
  const server = serverTiming(h) ?? result.renderMs;
  parts.push(server !== null && server !== undefined ? `rendered in ${fmtSeconds(server / 1000)}` : fmtSeconds(seconds));
  const mode = h.get('X-Symray-Mode');
  const table = /table;desc="?([a-z]+)/.exec(h.get('Server-Timing') || '');
  const why = h.get('X-Symray-Mode-Reason');
  if (mode) parts.push(mode === 'table' ? `deflection table${table ? ` (${table[1]})` : ''}` : `every pixel traced${why ? ` (${why})` : ''}`);
  const err = parseFloat(h.get('X-Table-Error')); /* the table's error bound, radians on the sky */
  if (Number.isFinite(err)) parts.push(`table error ≤ ${err.toExponential(1)} rad`);
  const diskErr = parseFloat(h.get('X-Disk-Error')); /* the disk's radii from the table, relative */
  if (Number.isFinite(diskErr)) parts.push(`disk error ≤ ${diskErr.toExponential(1)} (relative)`);
  const nrays = Number(h.get('X-Symray-Rays')), nsteps = Number(h.get('X-Symray-Steps'));
  if (nrays > 0) parts.push(`${fmtCount(nrays)} rays, ${fmtCount(nsteps)} steps`);
  if (isCacheHit(h)) parts.push('from the cache');
  $('#render-info').textContent = parts.join(' · ');
}

/* Server-Timing: render;dur=51.8, cache;desc="miss" -> 51.8 (ms). */
function serverTiming(h) {
  const st = h.get('Server-Timing');
  const m = st && /(?:^|,)\s*render;[^,]*dur=([0-9.eE+-]+)/.exec(st);
  return m ? Number(m[1]) : null;
}
const isCacheHit = h => /hit/i.test(h.get('X-Cache') || '');
const fmtCount = n => (n >= 1e6 ? `${(n / 1e6).toFixed(n >= 1e7 ? 0 : 1)} M` : n >= 1e4 ? `${Math.round(n / 1e3)} k` : String(n));
const fmtSeconds = s => (s < 1 ? `${Math.round(s * 1000)} ms` : s < 90 ? `${s.toFixed(s < 10 ? 2 : 1)} s`
  : `${Math.floor(s / 60)} min ${Math.round(s % 60)} s`);

/* An image's key: what its legend (at the image's foot) shows, in the
 * service's words; a status map's also names each colour and says why such
 * rays ended (its code is what a narrow image's legend shows instead). The
 * plain image has none. */
function showKey(v) {
  const key = $('#status-key');
  key.replaceChildren();
  const words = legends.get(v.output);
  key.hidden = !words;
  if (key.hidden) return;
  key.append(el('p', { class: 'hint', text: `The legend at the image's foot: ${words}.` }));
  if (v.output !== 'status' || !rayReasons.length) return;
  const list = el('ul', {});
  for (const r of rayReasons)
    list.append(el('li', { title: `code ${r.code}` }, el('span', { class: 'swatch', style: `background:${r.colour}` }),
      el('b', { text: ` ${r.name.replace(/_/g, ' ')} ` }), r.text));
  key.append(list);
}

/* The caption under the image, its alt text and the embed snippet's alt: one text. */
function showCaption(text) {
  $('#caption').textContent = text;
  $('#view').alt = text;
  embedAlt(text);
}

/* A zoomed view's caption names the image order at its centre: one ray
 * traced by the registry's closed form (no states). */
async function centreOrder(v) {
  const ref = [...integrators.values()].find(m => m.closed_form);
  const def = params.get('camera.fov') && Number(params.get('camera.fov').def);
  if (!ref || !(Number(v['camera.fov']) < def / 4) || !(Number(v.rg) > 0)) return;
  const W = Number(v['camera.width']), H = Number(v['camera.height']);
  try {
    const res = await fetch('v1/trace', { method: 'POST', headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify(Object.assign(sceneJson(v), { pixel: [Math.floor(W / 2), Math.floor(H / 2)], methods: [ref.name], states: 0 })) });
    if (!res.ok) return;
    const r = (await res.json()).results.find(x => x.method === ref.name);
    const order = r && (r.disk_hit ? r.disk_hit.order : r.order);
    if (Number.isInteger(order) && displayed && displayed.values === v) showCaption(captionOf(v, order));
  } catch (e) { /* the caption stays without the order */ }
}

/* The busy overlay: on or off, progress 0–1 (null: unknown), a line of text. */
export function showBusy(on, progress, text) {
  $('#busy').hidden = !on;
  $('#viewport').setAttribute('aria-busy', on ? 'true' : 'false');
  if (!on) return;
  const bar = $('#progress');
  if (progress === null || progress === undefined) bar.removeAttribute('value');
  else bar.value = Math.max(0, Math.min(1, progress));
  if (text) $('#busy-text').textContent = text;
}

/* While a new view renders, show the image on screen moved, turned and
 * scaled as the new camera would see it (exact for the centre, close
 * enough elsewhere). Only when nothing but the view changed. */
export function applyPreview() {
  const img = $('#view');
  if (!displayed) return;
  const same = [...params.keys()].every(p => DERIVED.has(p) || p === 'camera.fov' || p.startsWith('view.') ||
    String(values[p] ?? '') === String(displayed.values[p] ?? ''));
  const cD = cameraOf(displayed.values), cC = cameraOf(values);
  const fovOk = [cD.t, cC.t].every(t => Number.isFinite(t) && t > 0) && Number(values['camera.fov']) < 180;
  if (!same || !fovOk || dot(cC.f, cD.f) <= 0.05) {
    img.style.transform = '';
    img.classList.toggle('stale', true);
    return;
  }
  img.classList.remove('stale');
  const rect = img.getBoundingClientRect();
  const z = dot(cC.f, cD.f);
  const X = dot(cC.f, cD.right) / z / cD.t * rect.width / 2;
  const Y = -dot(cC.f, cD.u) / z / (cD.t * cD.H / cD.W) * rect.height / 2;
  const s = cD.t / cC.t;
  const rot = -Math.atan2(dot(cC.u, cD.right), dot(cC.u, cD.u));
  const c = Math.cos(rot), sn = Math.sin(rot);
  const tx = -(s * X * c - s * Y * sn), ty = -(s * X * sn + s * Y * c);
  const still = Math.abs(tx) < 0.01 && Math.abs(ty) < 0.01 && Math.abs(s - 1) < 1e-6 && Math.abs(rot) < 1e-6;
  img.style.transform = still ? '' : `translate(${tx}px, ${ty}px) rotate(${rot}rad) scale(${s})`;
}
