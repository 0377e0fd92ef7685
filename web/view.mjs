/* view.mjs — the page's pure maths: yaw, pitch and roll relative to looking
 * at the hole ↔ camera.forward and camera.up, the camera the service builds
 * (README, "Camera convention") and the direction through an image point,
 * the shadow's angular radius, and the scene a set of values names: its
 * canonical query (sorted, defaults dropped, as the service's
 * Content-Location) and its JSON. Owns the page-only view fields.
 * Must not: touch the DOM or fetch (node's test runner imports it); know a
 * field's range or default (params.mjs reads them from the service).
 *
 * The hole is at the origin; the observer at P = r (sinθ cosφ, sinθ sinφ,
 * cosθ). The base frame looks at the hole: f0 = −P/|P|, u0 = the part of
 * the default camera.up (z = (0, 0, 1)) orthogonal to f0 (x = (1, 0, 0)
 * when the two are parallel, as the service does), right0 = f0 × u0. With yaw ψ (to the
 * right), pitch α (up) and roll ρ:
 *
 *   h       = cosψ f0 + sinψ right0                 (turned, still level)
 *   forward = cosα h + sinα u0
 *   u1      = −sinα h + cosα u0                      (the camera's up before roll)
 *   right1  = −sinψ f0 + cosψ right0 = forward × u1
 *   up      = cosρ u1 + sinρ right1
 *
 * The service builds right = normalize(forward × up), u = right × forward,
 * which gives right = cosρ right1 − sinρ u1 and u = up: a positive roll
 * tilts the camera's top to the right. With ψ = α = ρ = 0 the page sends
 * neither vector (the service's defaults). The inverse is viewFromVectors.
 */
import { params, follows } from './params.mjs';

/* Page-only fields: the view direction relative to looking at the hole.
 * They become camera.forward and camera.up (viewVectors). */
export const VIEW_PARAMS = [
  { path: 'view.yaw', type: 'number', unit: 'deg', min: -180, max: 180, def: '0', page: true,
    help: 'Turn right (positive) or left of the direction to the hole.' },
  { path: 'view.pitch', type: 'number', unit: 'deg', min: -90, max: 90, def: '0', page: true,
    help: 'Look up (positive) or down from the direction to the hole.' },
  { path: 'view.roll', type: 'number', unit: 'deg', min: -180, max: 180, def: '0', page: true,
    help: "Tilt the camera's top to the right (positive): the scene turns counter-clockwise." },
];

/* Scene fields the page derives from view.* instead of offering as controls. */
export const DERIVED = new Set(['camera.forward', 'camera.up']);

export const RAD = Math.PI / 180;
export const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const add = (...vs) => vs.reduce((s, v) => [s[0] + v[0], s[1] + v[1], s[2] + v[2]], [0, 0, 0]);
const norm = a => Math.hypot(a[0], a[1], a[2]);
const unit = a => { const n = norm(a); return n > 0 ? scale(a, 1 / n) : a; };

/* The angle between two directions, in degrees (accurate for tiny angles, unlike acos). */
export function angleBetween(a, b) {
  a = unit(a); b = unit(b);
  return Math.atan2(norm(cross(a, b)), dot(a, b)) / RAD;
}

/* camera.up as the service has it when a scene names none: the up of the
 * view that looks at the hole (yaw = pitch = roll = 0). */
export const defaultUp = () => params.get('camera.up').def.split(',').map(Number);

/* f0, u0, right0 of the observer in values `v`. */
export function baseFrame(v) {
  const th = Number(v['observer.theta']) * RAD, ph = Number(v['observer.phi']) * RAD;
  const f0 = [-Math.sin(th) * Math.cos(ph), -Math.sin(th) * Math.sin(ph), -Math.cos(th)];
  let up = defaultUp();
  if (norm(cross(f0, up)) < 1e-9) up = [1, 0, 0];
  const u0 = unit(add(up, scale(f0, -dot(up, f0))));
  return { f0, u0, r0: cross(f0, u0) };
}

/* camera.forward and camera.up (and the camera's frame before roll) for
 * the yaw, pitch and roll of `v`, in degrees. */
export function viewVectors(v) {
  const b = baseFrame(v);
  const psi = Number(v['view.yaw'] || 0) * RAD, al = Number(v['view.pitch'] || 0) * RAD, rho = Number(v['view.roll'] || 0) * RAD;
  const h = add(scale(b.f0, Math.cos(psi)), scale(b.r0, Math.sin(psi)));
  const forward = add(scale(h, Math.cos(al)), scale(b.u0, Math.sin(al)));
  const u1 = add(scale(h, -Math.sin(al)), scale(b.u0, Math.cos(al)));
  const right1 = add(scale(b.f0, -Math.sin(psi)), scale(b.r0, Math.cos(psi)));
  const up = add(scale(u1, Math.cos(rho)), scale(right1, Math.sin(rho)));
  return { forward, up, u1, right1 };
}

/* yaw, pitch (deg) of direction `d` in base frame `b`. */
export function yawPitchOf(d, b) {
  d = unit(d);
  return {
    yaw: Math.atan2(dot(d, b.r0), dot(d, b.f0)) / RAD,
    pitch: Math.asin(Math.max(-1, Math.min(1, dot(d, b.u0)))) / RAD,
  };
}

/* yaw, pitch, roll (deg) from camera.forward and camera.up. */
export function viewFromVectors(v, forward, up) {
  const b = baseFrame(v);
  const f = unit(forward);
  const yp = yawPitchOf(f, b);
  const w = viewVectors(Object.assign({}, v, { 'view.yaw': yp.yaw, 'view.pitch': yp.pitch, 'view.roll': 0 }));
  let u = up;
  if (norm(cross(f, u)) < 1e-12 * norm(u)) u = [1, 0, 0];
  u = unit(add(u, scale(f, -dot(u, f))));
  return { yaw: yp.yaw, pitch: yp.pitch, roll: Math.atan2(dot(u, w.right1), dot(u, w.u1)) / RAD };
}

/* The camera the service builds for these values (README's convention). */
export function cameraOf(v) {
  const w = viewVectors(v);
  const f = unit(w.forward);
  let up = w.up;
  if (norm(cross(f, up)) < 1e-12) up = [1, 0, 0];
  const right = unit(cross(f, up));
  return { f, right, u: cross(right, f), t: Math.tan(Number(v['camera.fov']) * RAD / 2),
           W: Number(v['camera.width']), H: Number(v['camera.height']) };
}

/* The direction through image point (px, py), in pixels from the top left. */
export function directionAt(cam, px, py) {
  const a = cam.t * (2 * px / cam.W - 1), c = cam.t * (cam.H / cam.W) * (1 - 2 * py / cam.H);
  return unit(add(cam.f, scale(cam.right, a), scale(cam.u, c)));
}

/* Angular radius of the shadow seen by a static observer at r:
 * sin ψc = (b_c / r) √(1 − rg/r), b_c = (3√3/2) rg; beyond 90° inside the
 * photon sphere. null without a hole. */
export function shadowRadius(v) {
  const rg = Number(v.rg), r = Number(v['observer.r']);
  if (!(rg > 0) || !(r > rg)) return null;
  const s = Math.min(1, (1.5 * Math.sqrt(3) * rg / r) * Math.sqrt(1 - rg / r));
  const psi = Math.asin(s) / RAD;
  return r >= 1.5 * rg ? psi : 180 - psi;
}

/* Shortest decimal of x with `digits` significant digits. */
export function fmt(x, digits) {
  if (!Number.isFinite(x)) return String(x);
  if (Math.abs(x) < 1e-15) return '0';
  return String(Number(x.toPrecision(digits)));
}

/* Significant digits that keep a view angle finer than a pixel. */
export function viewDigits(v) {
  const pix = Number(v['camera.fov']) * RAD / Math.max(1, Number(v['camera.width']) || 1);
  const d = Math.ceil(-Math.log10(pix)) + 3;
  return Number.isFinite(d) ? Math.max(6, Math.min(17, d)) : 17;
}

/* An angle in (−180, 180]. */
export const wrap180 = a => { const x = ((a + 180) % 360 + 360) % 360 - 180; return x === -180 ? 180 : x; };

/* The texts a query gives a nullable number for "no value" (infinity). */
const NONE_TEXT = /^(inf|\+inf|infinity|null)$/i;

/* Does `text` spell the default of field `info`? */
export function isDefault(info, text) {
  if (text === undefined || text === null) return true;
  const t = String(text).trim();
  if (info.type === 'number' && info.nullable && (t === '' || NONE_TEXT.test(t)))
    return NONE_TEXT.test(info.def) || info.def === '';
  if (t === info.def) return true;
  if ((info.type === 'number' || info.type === 'integer') && t !== '' && info.def !== '' &&
      Number.isFinite(Number(t)) && Number(t) === Number(info.def)) return true;
  if (info.type === 'vec3' && t !== '' && info.def.includes(',')) {
    const a = t.split(',').map(Number), b = info.def.split(',').map(Number);
    return a.length === 3 && a.every((x, i) => x === b[i]);
  }
  return false;
}

/* The scene's non-default fields as [path, text], sorted by path: the
 * query of GET /v1/render.png. The view becomes camera.forward/up. */
function sceneEntries(v) {
  const out = [];
  for (const [path, info] of params) {
    if (info.page || DERIVED.has(path)) continue;
    let t = v[path];
    if (t === undefined || t === null) continue;
    t = String(t).trim();
    if (info.type === 'number' && info.nullable && t === '') t = 'inf';
    if (t === '' && info.type !== 'string') continue;
    if (info.follows && follows(path, v)) continue; /* the service's own */
    if (!isDefault(info, t)) out.push([path, t]);
  }
  if (Number(v['view.yaw'] || 0) || Number(v['view.pitch'] || 0) || Number(v['view.roll'] || 0)) {
    const w = viewVectors(v), d = viewDigits(v);
    out.push(['camera.forward', w.forward.map(x => fmt(x, d)).join(',')]);
    const up = w.up.map(x => fmt(x, d)).join(',');
    if (!params.has('camera.up') || !isDefault(params.get('camera.up'), up)) out.push(['camera.up', up]);
  }
  out.sort((a, b) => (a[0] < b[0] ? -1 : a[0] > b[0] ? 1 : 0));
  return out;
}

/* A query string of [key, text] pairs, commas kept as they are. */
export const queryString = entries =>
  entries.map(([k, t]) => encodeURIComponent(k) + '=' + encodeURIComponent(t).replace(/%2C/g, ',')).join('&');

/* The canonical query of the scene in values `v`. */
export const queryOf = v => queryString(sceneEntries(v));

/* The same scene as a JSON object (POST /v1/trace, /v1/jobs). A value that
 * does not parse is sent as typed, so the service names the field. */
export function sceneJson(v) {
  const root = {};
  for (const [path, t] of sceneEntries(v)) {
    const info = params.get(path) || { type: 'string' };
    let val = t;
    if (info.type === 'number' || info.type === 'integer') {
      if (info.nullable && NONE_TEXT.test(t)) val = null;
      else if (t !== '' && Number.isFinite(Number(t))) val = Number(t);
    } else if (info.type === 'vec3') {
      if (/^null$/i.test(t)) val = null;
      else {
        const parts = t.replace(/^\[|\]$/g, '').split(',').map(s => s.trim());
        if (parts.length === 3 && parts.every(s => s !== '' && Number.isFinite(Number(s)))) val = parts.map(Number);
      }
    }
    const keys = path.split('.');
    let o = root;
    for (const k of keys.slice(0, -1)) o = o[k] = o[k] || {};
    o[keys[keys.length - 1]] = val;
  }
  return root;
}
