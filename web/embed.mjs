/* embed.mjs — the "Embed this view" panel: only the canonical URL
 * (Content-Location) of the image on screen, made absolute from the page's
 * own origin, a responsive <img> snippet whose alt is the caption, a curl
 * command, a "Download PNG" of the very bytes on screen, copying them, and a
 * line saying when the controls differ from the image on screen and why
 * (being rendered, refused, too slow for one request, cancelled).
 * Owns #embed.
 * Must not: build a URL from the controls (an address that was never
 * rendered may fail or take minutes).
 */
import { $ } from './dom.mjs';

/* The image on screen: {url (absolute), W, H, alt, tooCostly}, or null. */
let shown = null;

/* Is `host` this computer only (so no visitor can reach it)? */
const loopback = host => /^(localhost|127(\.\d+){3}|\[?::1\]?)$/i.test(host);

function write() {
  if (!shown) return;
  const url = shown.url;
  $('#embed-url').value = url;
  $('#embed-open').href = url;
  const alt = shown.alt.replace(/&/g, '&amp;').replace(/"/g, '&quot;');
  $('#embed-img').value = `<img src="${url.replace(/&/g, '&amp;')}" width="${shown.W}" height="${shown.H}" ` +
    `style="width: 100%; height: auto" alt="${alt}">`;
  $('#embed-curl').value = `curl -o symray.png '${url}'`;
  const origin = new URL(url).origin, host = new URL(url).hostname;
  $('#embed-reach').textContent = loopback(host)
    ? `This address is on this computer only (${origin}): visitors of your page cannot reach it. ` +
      'Embed from a symray server they can reach, with its address in place of this one.'
    : `Visitors' browsers fetch the image from ${origin}, so it must stay reachable to them.` +
      (shown.tooCostly ? ' This scene is over the service\'s budget for an immediate render, so an <img> of it will be refused; POST it to /v1/jobs instead.' : '');
}

/* A new image is on screen: `canonical` its Content-Location (a path),
 * `bytesUrl` an object URL of its PNG (for Download), `alt` its caption. */
export function showEmbed(canonical, { W, H, alt, bytesUrl, tooCostly = false }) {
  shown = { url: new URL(canonical, location.href).href, W, H, alt, tooCostly };
  const dl = $('#embed-download');
  dl.href = bytesUrl;
  dl.removeAttribute('aria-disabled');
  write();
  embedDiffers('');
}

/* The caption of the image on screen changed (the centre's order arrived). */
export function embedAlt(alt) {
  if (shown) { shown.alt = alt; write(); }
}

/* Says why the controls differ from the image whose address is offered
 * ('' when they do not). */
export function embedDiffers(why) {
  const line = $('#embed-differs');
  line.hidden = !why;
  line.textContent = why ? `${why} The address above is that of the image on screen.` : '';
}

/* Copies the text of field `id`; `button` says so for a moment, then reads Copy again. */
export async function copyFrom(id, button) {
  const field = document.getElementById(id);
  try {
    await navigator.clipboard.writeText(field.value);
  } catch (e) {
    field.select();
    document.execCommand && document.execCommand('copy');
  }
  button.textContent = 'Copied';
  $('#copy-status').textContent = 'Copied to the clipboard.';
  clearTimeout(button.copyTimer);
  button.copyTimer = setTimeout(() => { button.textContent = 'Copy'; $('#copy-status').textContent = ''; }, 1500);
}
