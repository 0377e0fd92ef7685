/* dom.mjs — the page's three DOM helpers: a query, an element builder and
 * the id of a field's control. Owns nothing else.
 */

export const $ = (sel, root = document) => root.querySelector(sel);

/* The id of field `path`'s input or select: f-camera-fov for camera.fov. */
export const idOf = path => 'f-' + path.replace(/[^a-zA-Z0-9]+/g, '-');

/* <tag attrs…>kids…</tag>: `class`, `text` (textContent), on* (listeners);
 * an attribute that is undefined, null or false is left out. */
export function el(tag, attrs = {}, ...kids) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v === true ? '' : v);
  }
  for (const k of kids) if (k) e.append(k);
  return e;
}
