/* caption.mjs — what the picture on screen shows, in plain words: the
 * distance in rg, the shadow and the ring, the disk, the zoom and the image
 * order at the view's centre, or what a diagnostic map measures. One text
 * serves the caption under the image, the image's alt text and the embed
 * snippet's alt.
 * Must not: fetch or touch the DOM (node's test runner may import it); know
 * a field's range or default (params.mjs has them).
 */
import { params } from './params.mjs';
import { shadowRadius } from './view.mjs';

/* A number for a sentence: at most 3 significant digits, no exponent below 1e6. */
const words = x => {
  const a = Math.abs(x);
  if (!Number.isFinite(x)) return String(x);
  if (a >= 1e6 || (a > 0 && a < 1e-3)) return x.toExponential(1).replace('e+', 'e');
  return String(Number(x.toPrecision(3)));
};

/* The human name of choice `value` of field `path` (the parameter table's label when it has one). */
export function choiceName(path, value) {
  const info = params.get(path);
  return (info && info.labels && info.labels[value]) || value;
}

/* What the sky of values `v` is, for a sentence. */
function skyWords(v) {
  if (v['sky.kind'] === 'image') return `the stored panorama “${v['sky.image']}”`;
  return `the sky “${choiceName('sky.kind', v['sky.kind'])}”`;
}

/* The caption of the scene in values `v`; `centreOrder`, when known, is the
 * image order of the ray through the view's centre (a trace tells it). */
export function captionOf(v, centreOrder) {
  const rg = Number(v.rg), r = Number(v['observer.r']), fov = Number(v['camera.fov']);
  const out = v.output || 'image';
  const where = rg > 0 ? `from ${words(r / rg)} rg` : `from r = ${words(r)}`;
  if (!(rg > 0)) return `Flat space (rg = 0): no black hole, ${skyWords(v)} seen along straight rays, a ${words(fov)}° view.`;
  const diag = out !== 'image' && out !== 'order' && out !== 'redshift';
  const parts = [];
  if (diag) {
    parts.push(`A diagnostic map, not a picture (${choiceName('output', out)}): every pixel's ray traced and coloured by what it measured, ` +
      `seen ${where} (rg is the Schwarzschild radius); the shadow is black, and the bar at the bottom is the scale` +
      (out === 'status' ? ' (a colour per way a ray ended).' : ' (its numbers are powers of ten).'));
  } else if (out === 'order') {
    parts.push(`Each pixel coloured by its image order, the half-turns its light made round the hole, seen ${where} ` +
      '(rg is the Schwarzschild radius): 0 is the direct view, 1 the light bent once round the back, and so on, each ring thinner.');
  } else if (out === 'redshift') {
    parts.push(`The disk's light coloured by its frequency shift g seen ${where} (rg is the Schwarzschild radius): ` +
      'above 1 toward the blue (the side coming toward us), below 1 toward the red.');
  } else {
    parts.push(`A black hole seen ${where} (rg is the Schwarzschild radius, the horizon's size), against ${skyWords(v)}.`);
    parts.push('The dark disc is its shadow: rays aimed there fall in. At its edge the sky is seen again and again, ' +
      'bent once, twice and more round the hole (the photon ring); farther out the stars are pushed outward by the bending.');
    if (v['disk.kind'] && v['disk.kind'] !== 'none')
      parts.push('The glowing thin disk of gas orbits in the hole\'s equatorial plane: its approaching side is brighter and bluer, ' +
        'and the far side shows above the shadow, lifted by the bending.');
  }
  const psi = shadowRadius(v);
  const yaw = Number(v['view.yaw'] || 0), pitch = Number(v['view.pitch'] || 0);
  const def = params.get('camera.fov') ? Number(params.get('camera.fov').def) : 60;
  if (psi !== null && fov < def / 4) {
    const off = Math.hypot(Math.abs(yaw) - psi, pitch);
    parts.push(`Zoomed ${words(def / fov)}× ` + (off < fov ? 'onto the shadow\'s edge' : 'in') +
      (Number.isInteger(centreOrder) ? `: the centre shows image order ${centreOrder}, light that went ${centreOrder} half-turn${centreOrder === 1 ? '' : 's'} round the hole.` : '.'));
  } else if (Number.isInteger(centreOrder) && centreOrder > 0) {
    parts.push(`The centre shows image order ${centreOrder}.`);
  }
  return parts.join(' ');
}
