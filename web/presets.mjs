/* presets.mjs — the page's content: the scenes its preset buttons set (the
 * paper's figures, the nested-images zoom, the thin disk and its photon
 * ring, the moving eyes, the defaults), the values the
 * page starts from, and the methods it first offers to compare.
 * Presets name scene values on purpose; everything else is the table's
 * defaults (params.mjs).
 */
import { params, integrators } from './params.mjs';
import { setValue } from './controls.mjs';
import { fmt, shadowRadius } from './view.mjs';
import { scheduleRender } from './render.mjs';
import { pushHistory } from './look.mjs';

/* Satoh et al. (2001), Fig. 6 and 9: rg = 0.5, the eye at r = 10, a 60°
 * view, the paper's explicit S4 at a fixed step of 0.01. The paper
 * integrated the 8-D state (frame global, traced per pixel: minutes); the
 * orbit plane gives the same rays from one deflection table in a fraction of
 * a second. */
const PAPER = { rg: '0.5', 'observer.r': '10', 'camera.fov': '60', 'integrator.method': 's4',
                'integrator.step': 'fixed', 'integrator.tau': '0.01' };

/* The thin disk of issue 13's picture. */
const DISK = { 'disk.kind': 'thin', 'observer.r': '30', 'observer.theta': '80', 'camera.fov': '70' };

/* Values `d` zoomed e^π toward the right-hand edge of the shadow, the edge
 * 30 % from the image's left. */
function zoomedOnEdge(d) {
  const fov = Number(d['camera.fov']) / Math.exp(Math.PI);
  d['camera.fov'] = fmt(fov, 8);
  d['view.yaw'] = fmt(shadowRadius(d) + 0.2 * fov, 12);
  return d;
}

/* Where the page starts, and every preset with it: the table's defaults,
 * rendered from a deflection table (fast at any size) unless a scene asks
 * otherwise. */
export const PAGE_DEFAULTS = { mode: 'table' };

/* The page's first view (an address without a hash): the default scene
 * seen from φ = −60°, where the Milky Way's band crosses the view and its
 * lensed image arcs round the shadow, 3 stops brighter than the star sky
 * as it comes, so the shadow, the ring and the stars read at a glance on
 * a phone (scripts/view-stats.mjs measures it: README, "The web page"). */
export const FIRST_VIEW = { 'observer.phi': '-60', 'camera.exposure': '3' };

function presetValues(name) {
  const d = {};
  for (const [p, info] of params) d[p] = info.def;
  Object.assign(d, PAGE_DEFAULTS);
  switch (name) {
    case 'fig6':
      /* Fig. 6: a photographed sky with the hole. The Hubble picture is not
       * ours to ship: the embedded star field (or upload a panorama). */
      return Object.assign(d, PAPER, { 'sky.kind': 'stars' });
    case 'fig9':
      /* Fig. 9: the same, against the four-colour sky of Fig. 7. */
      return Object.assign(d, PAPER, { 'sky.kind': 'four-color' });
    case 'nested':
      /* Fig. 10: zoomed e^π toward the shadow's edge, where the sky is seen
       * again after each extra half turn. */
      return zoomedOnEdge(Object.assign(d, { 'sky.kind': 'four-color', 'camera.samples': '2' }));
    case 'disk':
      /* Issue 13's picture: a thin Page-Thorne disk seen from 10° above its
       * plane, the approaching side (left) brighter and bluer, the far side
       * lifted above the shadow. */
      return Object.assign(d, DISK);
    case 'ring':
      /* The same disk, zoomed e^π toward the shadow's edge: the thin
       * subrings of disk light whose rays went half a turn and more round
       * the hole ("Next nested image" goes a ring deeper). */
      return zoomedOnEdge(Object.assign(d, DISK, { 'camera.samples': '2' }));
    case 'orbit6':
      /* A circular orbit at 6 rg (v = 0.32 c eastward): the sky ahead crowds
       * toward the direction of motion and blueshifts, behind it reddens. */
      return Object.assign(d, { 'observer.r': '6', 'observer.motion': 'orbit', 'camera.fov': '90' });
    case 'infall':
    case 'infall-back':
      /* Falling from rest at infinity, now at 3 rg (v = 0.58 c inward):
       * looking at the hole its shadow shrinks; looking back up the way it
       * came, the sky is redshifted and spread out. */
      return Object.assign(d, { 'observer.r': '3', 'observer.motion': 'infall', 'camera.fov': '90' },
        name === 'infall-back' ? { 'view.yaw': '180' } : {});
    default:
      return d;
  }
}

/* What each preset shows and why, said beside the buttons when it is chosen
 * (the fields it sets are listed after it, from its values). */
const NOTES = {
  fig6: 'Satoh et al. (2001), Fig. 6: the star field seen from r = 10 with rg = 0.5, through the paper\'s S4 at a fixed step ' +
    'of 0.01. rg = 0.5 at r = 10 is the default scene (rg = 1 at r = 20) at half the size, and light has no scale, so the ' +
    'picture is the same as Defaults\'; only the integrator is the paper\'s (the paper traced every pixel for minutes; one ' +
    'deflection table gives the same rays here).',
  fig9: 'Satoh et al. (2001), Fig. 9: the paper\'s scene against its four-colour test sky (Fig. 7), where each quarter of the sky ' +
    'has its colour, so you can see which part of the sky each ring shows.',
  nested: 'The paper\'s Fig. 10: zoomed e^π (about 23×) toward the shadow\'s edge, where the sky is seen again after each extra ' +
    'half-turn of light round the hole. “Next nested image” goes one more half-turn deeper.',
  disk: 'A thin disk of hot gas (Page–Thorne) seen from 30 rg, 10° above its plane: the side coming toward us is brighter and ' +
    'bluer, and the far side shows above the shadow, its light bent over the hole.',
  ring: 'The same disk, zoomed e^π toward the shadow\'s edge: the thin rings of disk light whose rays went half a turn and more ' +
    'round the hole (the photon ring). “Next nested image” shows the next, thinner one.',
  orbit6: 'An eye in a circular orbit at 6 rg, moving at 0.32 c: the sky ahead crowds toward the direction of motion and ' +
    'turns bluer, the sky behind spreads out and reddens.',
  infall: 'An eye falling in from rest far away, now at 3 rg and 0.58 c inward, looking at the hole: its motion makes the ' +
    'shadow look smaller than a resting eye there would see it.',
  'infall-back': 'The same falling eye looking back up the way it came: the sky it leaves is redshifted and spread out.',
  default: 'The table\'s defaults: the star field seen from 20 rg, looking at the hole, at the sky\'s own brightness ' +
    '(the page opens 3 stops brighter, from φ = −60°, where the Milky Way shows).',
};

/* "rg = 0.5, observer.r = 10, …": the fields a preset sets away from the defaults. */
function setsText(vals) {
  const out = [];
  for (const [p, t] of Object.entries(vals)) {
    const info = params.get(p);
    if (!info || t === undefined || String(t) === info.def || (p in PAGE_DEFAULTS)) continue;
    const shown = info.type === 'number' && Number.isFinite(Number(t)) ? String(Number(Number(t).toPrecision(4))) : t;
    out.push(`${p} = ${(info.labels && info.labels[t]) || shown}`);
  }
  return out.length ? ` It sets ${out.join(', ')}.` : ' It sets every field to its default.';
}

export function applyPreset(name) {
  pushHistory();
  const vals = presetValues(name);
  const note = document.getElementById('preset-note');
  if (note) note.textContent = (NOTES[name] || '') + setsText(vals);
  for (const [p, t] of Object.entries(vals)) if (t !== undefined) setValue(p, t);
  for (const b of document.querySelectorAll('[data-preset]')) b.setAttribute('aria-pressed', b.dataset.preset === name ? 'true' : 'false');
  scheduleRender(0);
}

/* The methods the trace panel first compares: the scene's, the paper's, and
 * the first of the registry of each other kind it flags: a classic explicit
 * method (neither symplectic nor adaptive), an adaptive one, and the closed
 * form (the reference the others are measured against). */
export function comparison(sceneMethod) {
  const first = test => [...integrators.values()].find(test);
  const picks = [
    integrators.get(sceneMethod), integrators.get(PAPER['integrator.method']),
    first(m => m.explicit && !m.symplectic && !m.adaptive), first(m => m.adaptive), first(m => m.closed_form),
  ];
  return new Set(picks.filter(Boolean).map(m => m.name));
}
