/* main.mjs — the page's start: reads what the service publishes (the
 * parameter table, the integrator registry, the stored skies), builds the
 * panels from it, sets the start values (defaults, the page's own, then the
 * address's hash), wires the buttons and renders. If /openapi.json cannot be
 * read the page says so and stops: it has no fields of its own to guess.
 * Owns nothing but the wiring.
 */
import { $ } from './dom.mjs';
import { params, loadParams, loadIntegrators } from './params.mjs';
import { VIEW_PARAMS, cameraOf, directionAt, queryOf, sceneJson, shadowRadius, viewFromVectors, viewVectors } from './view.mjs';
import { buildControls, onValues, setValue, values } from './controls.mjs';
import { showMessage } from './problems.mjs';
import { loadSkies, uploadWidget } from './skies.mjs';
import { applyPreview, cancelCurrent, scheduleRender, showBusy } from './render.mjs';
import { copyFrom } from './embed.mjs';
import { loadHash } from './hash.mjs';
import { buildTraceMethods, refreshTraceMethods, setupTrace } from './trace.mjs';
import { refreshLook, setupLook } from './look.mjs';
import { PAGE_DEFAULTS, applyPreset, comparison } from './presets.mjs';
import { loadFilmParams, setupFilm } from './film.mjs';

async function getJson(url) {
  const res = await fetch(url);
  if (!res.ok) throw new Error(`HTTP ${res.status}`);
  return res.json();
}

/* A stored sky becomes the scene's sky. */
function skyStored(name) {
  setValue('sky.kind', 'image');
  setValue('sky.image', name);
  scheduleRender(0);
}

async function start() {
  try {
    const doc = await getJson('openapi.json');
    loadParams(doc, VIEW_PARAMS);
    loadFilmParams(doc);
  } catch (e) {
    const text = `The parameter table (/openapi.json) could not be read (${e.message}). ` +
      'Every field, range and default of this page comes from it, so there is nothing to show. Is symray serve running? Reload to try again.';
    $('#controls-loading').textContent = 'No parameter table: no controls.';
    showMessage(text);
    return;
  }
  try {
    loadIntegrators(await getJson('v1/integrators'));
  } catch (e) {
    $('#trace-empty').textContent = `The integrator registry (/v1/integrators) could not be read (${e.message}): ` +
      'a click traces with the scene\'s own method only.';
  }
  onValues(refreshTraceMethods);
  onValues(refreshLook);
  buildControls({ changed: scheduleRender, extras: { 'g-sky': uploadWidget(skyStored) } });
  for (const [p, info] of params) setValue(p, info.def);
  for (const [p, t] of Object.entries(PAGE_DEFAULTS)) setValue(p, t);
  loadHash();
  buildTraceMethods(comparison(values['integrator.method']));
  await loadSkies();
  for (const b of document.querySelectorAll('[data-preset]')) b.addEventListener('click', () => applyPreset(b.dataset.preset));
  for (const b of document.querySelectorAll('button.copy')) b.addEventListener('click', () => copyFrom(b.dataset.copy, b));
  $('#cancel').addEventListener('click', () => { cancelCurrent(); showBusy(false); $('#render-info').textContent = 'Render cancelled.'; });
  window.addEventListener('resize', applyPreview);
  setupLook();
  setupTrace();
  setupFilm();
  document.body.classList.add('ready');
  scheduleRender(0);
}

/* For the browser test and the curious: the view math, read-only. */
window.symray = Object.freeze({ viewVectors, viewFromVectors, cameraOf, directionAt, shadowRadius, queryOf, sceneJson, values });

start();
