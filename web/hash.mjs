/* hash.mjs — the page's state in its address (#path=text&…): every field
 * that is not its default, view.* included, so a reload or a shared link
 * shows the same view; a hash that names camera.forward/up (a canonical
 * query pasted in) becomes yaw, pitch and roll.
 * Must not: write camera.forward/up (the view fields stand for them).
 */
import { params } from './params.mjs';
import { values, setValue, setView } from './controls.mjs';
import { DERIVED, defaultUp, isDefault, queryString, viewFromVectors } from './view.mjs';

export function saveHash() {
  const entries = [];
  for (const [path, info] of params) {
    const t = values[path];
    if (!DERIVED.has(path) && t !== undefined && t !== '' && !isDefault(info, t)) entries.push([path, t]);
  }
  const hash = entries.length ? '#' + queryString(entries) : '';
  if (hash === location.hash) return;
  try { window.history.replaceState(null, '', location.pathname + location.search + hash); } catch (e) { /* file: or sandboxed */ }
}

/* Sets the values the hash names; false if there is none. */
export function loadHash() {
  const h = location.hash.replace(/^#/, '');
  if (!h) return false;
  let fwd = null, up = null;
  for (const [k, val] of new URLSearchParams(h)) {
    if (k === 'camera.forward') fwd = val.split(',').map(Number);
    else if (k === 'camera.up') up = val.split(',').map(Number);
    else if (params.has(k)) setValue(k, val);
  }
  if (fwd && fwd.length === 3 && fwd.every(Number.isFinite)) {
    const w = viewFromVectors(values, fwd, up && up.length === 3 ? up : defaultUp());
    setView({ 'view.yaw': w.yaw, 'view.pitch': w.pitch, 'view.roll': w.roll });
  }
  return true;
}
