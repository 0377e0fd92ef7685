/* embed.mjs — the "Embed this view" panel: the canonical image URL (the
 * service's Content-Location once a render answers, the page's own query
 * until then), an <img> snippet and a curl command, and copying them.
 * Owns #embed.
 */
import { $ } from './dom.mjs';
import { values } from './controls.mjs';
import { queryOf } from './view.mjs';

/* Shows the address of the scene in `values`: `canonical` (a path) when the
 * service gave one; `tooCostly` when only a job could render it. */
export function updateEmbed(canonical, tooCostly) {
  const q = queryOf(values);
  const path = canonical || ('/v1/render.png' + (q ? '?' + q : ''));
  const abs = new URL(path, location.href).href;
  $('#embed-url').value = abs;
  $('#embed-open').href = abs;
  const w = values['camera.width'], h = values['camera.height'];
  const alt = 'A simulated view near a black hole (symray)';
  $('#embed-img').value = `<img src="${abs.replace(/&/g, '&amp;')}" width="${w}" height="${h}" alt="${alt}">`;
  $('#embed-curl').value = `curl -o symray.png '${abs}'`;
  const note = tooCostly ? ' This scene is over the service\'s budget for an immediate render, so an <img> of it will be refused; POST it to /v1/jobs instead.' : '';
  $('#copy-status').textContent = note;
}

/* Copies the text of field `id`; `button` says so for a moment. */
export async function copyFrom(id, button) {
  const field = document.getElementById(id);
  try {
    await navigator.clipboard.writeText(field.value);
  } catch (e) {
    field.select();
    document.execCommand && document.execCommand('copy');
  }
  const old = button.textContent;
  button.textContent = 'Copied';
  $('#copy-status').textContent = 'Copied to the clipboard.';
  setTimeout(() => { button.textContent = old; }, 1500);
}
