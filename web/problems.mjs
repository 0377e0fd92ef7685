/* problems.mjs — how the service's refusals reach the user: a problem body
 * read from any response (RFC 9457), the text under the field it names (a
 * camera.forward/up problem goes to the view controls), and the message
 * line above the controls. Owns #message and each field's .error line.
 * Must not: decide what a problem means (the service's detail says it).
 */
import { $, el, idOf } from './dom.mjs';
import { DERIVED } from './view.mjs';

/* The problem in a refused response; a body that is not JSON becomes one. */
export async function problemOf(res) {
  const type = res.headers.get('Content-Type') || '';
  try {
    if (/json/.test(type)) return await res.json();
    const text = await res.text();
    return { status: res.status, title: res.statusText || `HTTP ${res.status}`, detail: text.slice(0, 300) };
  } catch (e) {
    return { status: res.status, title: `HTTP ${res.status}`, detail: '' };
  }
}

/* A problem's words: the service's detail, a sentence that says the rule
 * with its values and what it got (the service words it, error.c), shown as
 * it comes; a title alone gets its full stop. */
const sentence = t => (/[.!?]$/.test(t.trim()) ? t.trim() : t.trim() + '.');
export function problemText(p) {
  return sentence(p.detail || p.title || 'The service refused the request');
}

/* The .field a problem's field belongs to (forward/up: the view). */
function fieldFor(field) {
  if (!field) return null;
  const path = DERIVED.has(field) ? 'view.yaw' : field;
  return document.querySelector(`.field[data-path="${path}"]`);
}

/* The field's own input or select (not its slider). */
const controlOf = f => document.getElementById(idOf(f.dataset.path));

/* Shows `text` (or clears it, '') under field `path`; false if it has no control. */
export function fieldError(path, text) {
  const f = fieldFor(path);
  if (!f) return false;
  f.classList.toggle('invalid', !!text);
  f.querySelector('.error').textContent = text;
  const input = controlOf(f);
  if (input) input.setAttribute('aria-invalid', text ? 'true' : 'false');
  if (text) { const adv = f.closest('details'); if (adv) adv.open = true; }
  return true;
}

export function clearErrors() {
  for (const f of document.querySelectorAll('.field.invalid')) fieldError(f.dataset.path, '');
  showMessage('');
}

/* Problem `p` under its field and in the message line; `where` names what
 * was refused when it was not the render ("Trace"). */
export function showProblem(p, where) {
  clearErrors();
  const text = problemText(p);
  const f = fieldFor(p.field);
  const label = f && f.querySelector('.name').textContent;
  const placed = fieldError(p.field, label ? `${label}: ${text}` : text);
  const prefix = where ? `${where}: ` : '';
  const what = p.title || 'Error';
  showMessage(placed ? `${prefix}${what} in “${label}” (${p.field}). ${text}` : `${prefix}${what}. ${text}`, placed && p.field);
}

/* The message line: `text`, and a button to the field it is about. */
export function showMessage(text, field) {
  const m = $('#message');
  m.replaceChildren();
  m.hidden = !text;
  if (!text) return;
  m.append(text);
  if (field) {
    const go = el('button', { type: 'button', class: 'quiet small', text: 'Go to the field' });
    go.addEventListener('click', () => { const f = fieldFor(field); if (f) controlOf(f).focus(); });
    m.append(' ', go);
  }
}
