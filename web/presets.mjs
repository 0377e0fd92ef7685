/* presets.mjs — the page's content: the scenes its preset buttons set (the
 * paper's figures, the nested-images zoom, the moving eyes, the defaults), the values the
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

/* Where the page starts, and every preset with it: the table's defaults,
 * rendered from a deflection table (fast at any size) unless a scene asks
 * otherwise. */
export const PAGE_DEFAULTS = { mode: 'table' };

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
    case 'nested': {
      /* Fig. 10: zoomed e^π toward the shadow's edge, where the sky is seen
       * again after each extra half turn; the edge sits 30 % from the left. */
      Object.assign(d, { 'sky.kind': 'four-color', 'camera.samples': '2' });
      const fov = Number(d['camera.fov']) / Math.exp(Math.PI);
      d['camera.fov'] = fmt(fov, 8);
      d['view.yaw'] = fmt(shadowRadius(d) + 0.2 * fov, 12);
      return d;
    }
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

export function applyPreset(name) {
  pushHistory();
  for (const [p, t] of Object.entries(presetValues(name))) if (t !== undefined) setValue(p, t);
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
