/* skies.mjs — stored skies: the list GET /v1/skies gives (offered to the
 * sky.image field), and uploading a panorama as a sky (PUT
 * /v1/skies/{name} with the operator's bearer token; JPEG and WebP
 * converted to PNG here first). Owns the upload box and what the service
 * said about its storage. The token is kept for this tab only
 * (sessionStorage), never in the URL or the page's saved state.
 * Must not: judge a name by any rule but the pattern /openapi.json gives.
 */
import { $, el, idOf } from './dom.mjs';
import { params, skyNamePattern } from './params.mjs';
import { problemOf } from './problems.mjs';

let skies = { storage: false, uploads: false, stored: [] };
const TOKEN_KEY = 'symray.upload-token';

/* Reads GET /v1/skies: offers the stored names to the sky.image field and
 * turns the upload box off when the service stores none. */
export async function loadSkies() {
  try {
    const res = await fetch('v1/skies');
    if (!res.ok) throw new Error(`HTTP ${res.status}`);
    const j = await res.json();
    skies = { storage: !!j.storage, uploads: !!j.uploads, stored: j.stored || [] };
  } catch (e) { skies = { storage: false, uploads: false, stored: [] }; }
  const box = $('#sky-upload-box');
  if (box) {
    box.querySelectorAll('input, button').forEach(x => { x.disabled = !skies.uploads; });
    if (!skies.uploads)
      $('#sky-upload-status').textContent = 'Uploads are off on this server (its operator starts it with --data-dir and --admin-token-file to allow them).';
  }
  const input = document.getElementById(idOf('sky.image'));
  if (!input) return;
  const list = document.getElementById('stored-skies') || document.body.appendChild(el('datalist', { id: 'stored-skies' }));
  list.replaceChildren(...skies.stored.map(s => el('option', { value: s.name })));
  input.setAttribute('list', 'stored-skies');
}

/* A name for an uploaded file: its base name in letters, digits, '_' and
 * '-', as long as the sky.image field allows; '' if the pattern refuses it. */
function suggestedName(file) {
  const info = params.get('sky.image');
  const name = file.name.replace(/\.[^.]*$/, '').replace(/[^A-Za-z0-9_-]+/g, '-').replace(/^[^A-Za-z0-9]+/, '')
    .slice(0, (info && info.max) || undefined) || 'sky';
  return !skyNamePattern || skyNamePattern.test(name) ? name : '';
}

/* The upload box; stored(name) is called once the service has the sky. */
export function uploadWidget(stored) {
  const box = el('div', { class: 'upload', id: 'sky-upload-box' });
  const file = el('input', { type: 'file', id: 'sky-file', accept: 'image/png,image/jpeg,image/webp', 'aria-describedby': 'sky-upload-status' });
  const name = el('input', { type: 'text', id: 'sky-name', autocomplete: 'off', spellcheck: 'false',
    pattern: skyNamePattern ? skyNamePattern.source.replace(/^\^|\$$/g, '') : undefined,
    placeholder: 'my-panorama', 'aria-describedby': 'sky-upload-status' });
  const token = el('input', { type: 'password', id: 'sky-token', autocomplete: 'off', spellcheck: 'false',
    placeholder: 'the operator\'s upload token', 'aria-describedby': 'sky-upload-status',
    value: sessionStorage.getItem(TOKEN_KEY) || '' });
  token.addEventListener('change', () => sessionStorage.setItem(TOKEN_KEY, token.value));
  const btn = el('button', { type: 'button', id: 'sky-upload', text: 'Upload' });
  const status = el('span', { class: 'help', id: 'sky-upload-status', role: 'status',
    text: 'An equirectangular panorama (2:1, longitude across, the +z pole at the top); PNG, or JPEG/WebP converted to PNG here.' });
  file.addEventListener('change', () => {
    const f = file.files && file.files[0];
    if (f && !name.value) name.value = suggestedName(f);
  });
  btn.addEventListener('click', () => uploadSky(file, name, token, status, btn, stored));
  box.append(
    el('div', { class: 'field' }, el('label', { for: 'sky-file' }, el('span', { class: 'name', text: 'Upload a panorama' })), file),
    el('div', { class: 'field' }, el('label', { for: 'sky-token' }, el('span', { class: 'name', text: 'Upload token' })), token),
    el('div', { class: 'field' }, el('label', { for: 'sky-name' }, el('span', { class: 'name', text: 'Store it as' })),
      el('div', { class: 'inputs' }, name, btn)),
    status);
  return box;
}

async function uploadSky(file, name, token, status, btn, stored) {
  const f = file.files && file.files[0];
  if (!f) { status.textContent = 'Choose an image file first.'; return; }
  if (skyNamePattern && !skyNamePattern.test(name.value)) {
    status.textContent = `The service takes a sky name that matches ${skyNamePattern.source}.`;
    name.focus();
    return;
  }
  btn.disabled = true;
  status.textContent = 'Uploading…';
  try {
    const body = f.type === 'image/png' ? f : await toPng(f);
    sessionStorage.setItem(TOKEN_KEY, token.value);
    const res = await fetch('v1/skies/' + encodeURIComponent(name.value),
      { method: 'PUT', headers: { 'Content-Type': 'image/png', Authorization: `Bearer ${token.value.trim()}` }, body });
    if (!res.ok) {
      const p = await problemOf(res);
      status.textContent = res.status === 401 ? 'Not stored: the upload token is missing or wrong (ask the server\'s operator).'
        : `Not stored: ${p.detail || p.title}`;
      if (res.status === 401) token.focus();
      return;
    }
    status.textContent = `Stored as “${name.value}”.`;
    await loadSkies();
    stored(name.value);
  } catch (e) {
    status.textContent = `Upload failed: ${e.message}`;
  } finally {
    btn.disabled = false;
  }
}

/* A JPEG or WebP panorama as PNG bytes (the service stores PNG only). */
async function toPng(f) {
  const bmp = await createImageBitmap(f);
  const c = document.createElement('canvas');
  c.width = bmp.width; c.height = bmp.height;
  c.getContext('2d').drawImage(bmp, 0, 0);
  return new Promise((ok, bad) => c.toBlob(b => (b ? ok(b) : bad(new Error('could not convert to PNG'))), 'image/png'));
}
