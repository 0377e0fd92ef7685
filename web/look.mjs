/* look.mjs — looking around on the image: drag to turn, wheel and pinch to
 * zoom about the pointer, a box to zoom into, the keyboard, "Next nested
 * image" (e^π about the shadow's edge), "Look at the hole", and "Back"
 * through the earlier views. A click (no drag) traces that pixel.
 * Owns the view history and the pointer's state.
 */
import { $ } from './dom.mjs';
import { params } from './params.mjs';
import { values, num, setView } from './controls.mjs';
import { RAD, baseFrame, cameraOf, directionAt, shadowRadius, yawPitchOf } from './view.mjs';
import { applyPreview, controlsChanged, displayed, scheduleRender } from './render.mjs';
import { tracePixel } from './trace.mjs';

const viewHistory = [];  // earlier views for "Back", the latest last
const HISTORY = 50;

/* The deepest the page zooms (the service takes any fov above its minimum). */
const FOV_FLOOR = 1e-9;
const clampFov = f => Math.max(FOV_FLOOR, params.get('camera.fov').min, Math.min(params.get('camera.fov').max, f));

const viewOf = v => ({ 'view.yaw': v['view.yaw'], 'view.pitch': v['view.pitch'], 'view.roll': v['view.roll'], 'camera.fov': v['camera.fov'] });

export function pushHistory() {
  viewHistory.push(viewOf(values));
  if (viewHistory.length > HISTORY) viewHistory.shift();
  $('#back').disabled = false;
}

function back() {
  const v = viewHistory.pop();
  if (v) setView(v);
  $('#back').disabled = viewHistory.length === 0;
  scheduleRender(0);
}

/* Point the view centre at image point (px, py) of the current camera. */
function lookAtPixel(px, py, fovNew) {
  const d = directionAt(cameraOf(values), px, py);
  const yp = yawPitchOf(d, baseFrame(values));
  setView({ 'view.yaw': yp.yaw, 'view.pitch': yp.pitch, 'camera.fov': fovNew === undefined ? undefined : clampFov(fovNew) });
}

/* "Next nested image": zoom by e^π about the shadow's edge on the right
 * (yaw = ψc, pitch 0), so the image of the next order lands where this
 * order's was. If the edge is out of view, go to it first. */
function nestedNext() {
  const psi = shadowRadius(values);
  if (psi === null) return;
  pushHistory();
  const k = Math.exp(Math.PI), fov = num('camera.fov');
  const yaw = num('view.yaw'), pitch = num('view.pitch');
  const halfH = fov / 2 * num('camera.height') / num('camera.width');
  const inView = Math.abs(yaw - psi) < fov / 2 && Math.abs(pitch) < halfH;
  if (inView) setView({ 'view.yaw': psi + (yaw - psi) / k, 'view.pitch': pitch / k, 'camera.fov': clampFov(fov / k) });
  else setView({ 'view.yaw': psi + 0.2 * fov / k, 'view.pitch': 0, 'view.roll': 0, 'camera.fov': clampFov(fov / k) });
  scheduleRender(0);
}

/* "Next nested image" needs a shadow. */
export function refreshLook() {
  $('#nested-next').disabled = shadowRadius(values) === null;
}

/* Image point (in the displayed image's pixels) under a pointer event. */
function pixelAt(e) {
  const r = $('#view').getBoundingClientRect();
  const W = displayed ? displayed.W : num('camera.width'), H = displayed ? displayed.H : num('camera.height');
  return { px: (e.clientX - r.left) / r.width * W, py: (e.clientY - r.top) / r.height * H, W, H, r };
}

/* The toolbar's view buttons. */
function setupButtons() {
  $('#nested-next').addEventListener('click', nestedNext);
  $('#box-zoom').addEventListener('click', e => {
    const on = e.currentTarget.getAttribute('aria-pressed') !== 'true';
    e.currentTarget.setAttribute('aria-pressed', String(on));
  });
  /* Esc leaves Zoom-box mode (and drops a box being drawn). */
  document.addEventListener('keydown', e => {
    if (e.key !== 'Escape' || $('#box-zoom').getAttribute('aria-pressed') !== 'true') return;
    $('#box-zoom').setAttribute('aria-pressed', 'false');
    $('#zoom-box').hidden = true;
  });
  $('#back').addEventListener('click', back);
  $('#reset-view').addEventListener('click', () => { pushHistory(); setView({ 'view.yaw': 0, 'view.pitch': 0, 'view.roll': 0 }); scheduleRender(0); });
}

export function setupLook() {
  setupButtons();
  const vp = $('#viewport'), img = $('#view'), box = $('#zoom-box');
  img.addEventListener('dragstart', e => e.preventDefault());
  let drag = null, pinch = null;
  const touches = new Map(); /* pointerId -> {x, y}: two of them pinch to zoom */
  const spread = () => { const [a, b] = [...touches.values()]; return Math.hypot(a.x - b.x, a.y - b.y); };
  vp.addEventListener('pointerdown', e => {
    if (e.button !== 0 || !displayed || e.target.closest('#busy')) return;
    touches.set(e.pointerId, { x: e.clientX, y: e.clientY });
    if (touches.size === 2) {
      drag = null;
      pushHistory();
      pinch = { d0: spread(), t0: Math.tan(num('camera.fov') * RAD / 2) };
      vp.setPointerCapture(e.pointerId);
      return;
    }
    drag = { x: e.clientX, y: e.clientY, moved: false, box: e.shiftKey || $('#box-zoom').getAttribute('aria-pressed') === 'true',
      start: Object.assign({}, values), p: pixelAt(e) };
    vp.setPointerCapture(e.pointerId);
    e.preventDefault();
  });
  vp.addEventListener('pointermove', e => {
    if (touches.has(e.pointerId)) touches.set(e.pointerId, { x: e.clientX, y: e.clientY });
    if (pinch && touches.size === 2) {
      const k = pinch.d0 / Math.max(1, spread());
      setView({ 'camera.fov': clampFov(2 * Math.atan(pinch.t0 * k) / RAD) });
      applyPreview();
      controlsChanged();
      return;
    }
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    if (!drag.moved && Math.hypot(dx, dy) < 5) return;
    if (!drag.moved) { drag.moved = true; pushHistory(); }
    if (drag.box) {
      const vr = vp.getBoundingClientRect();
      Object.assign(box.style, { left: `${Math.min(e.clientX, drag.x) - vr.left}px`, top: `${Math.min(e.clientY, drag.y) - vr.top}px`,
        width: `${Math.abs(dx)}px`, height: `${Math.abs(dy)}px` });
      box.hidden = false;
      return;
    }
    /* Drag the sky: the point grabbed stays under the pointer. */
    const k = drag.p.W / drag.p.r.width;
    const saved = Object.assign({}, values);
    Object.assign(values, viewOf(drag.start));
    lookAtPixel(drag.p.W / 2 - dx * k, drag.p.H / 2 - dy * k);
    const next = viewOf(values);
    Object.assign(values, saved);
    setView(next);
    applyPreview();
    controlsChanged();
  });
  const end = e => {
    touches.delete(e.pointerId);
    if (pinch) {
      if (touches.size < 2) { pinch = null; scheduleRender(0); }
      return;
    }
    if (!drag) return;
    const d = drag;
    drag = null;
    if (!d.moved) { tracePixel(pixelAt(e)); return; }
    if (d.box) {
      box.hidden = true;
      $('#box-zoom').setAttribute('aria-pressed', 'false');
      const p = pixelAt(e);
      const bw = Math.abs(p.px - d.p.px), bh = Math.abs(p.py - d.p.py);
      if (bw > 2 && bh > 2) {
        const t = Math.tan(num('camera.fov') * RAD / 2) * Math.max(bw / p.W, bh / p.H);
        lookAtPixel((p.px + d.p.px) / 2, (p.py + d.p.py) / 2, 2 * Math.atan(t) / RAD);
      }
    }
    scheduleRender(0);
  };
  vp.addEventListener('pointerup', end);
  vp.addEventListener('pointercancel', e => { touches.delete(e.pointerId); drag = pinch = null; box.hidden = true; });

  let wheelStart = 0;
  vp.addEventListener('wheel', e => {
    if (!displayed) return;
    e.preventDefault();
    if (performance.now() - wheelStart > 800) pushHistory();
    wheelStart = performance.now();
    const p = pixelAt(e);
    const dy = e.deltaMode === 1 ? e.deltaY * 30 : e.deltaY;
    const k = Math.exp(Math.max(-1, Math.min(1, dy * 0.002)));
    const t = Math.tan(num('camera.fov') * RAD / 2);
    /* Keep the sky under the cursor where it is. */
    const cx = p.px + (p.W / 2 - p.px) * k, cy = p.py + (p.H / 2 - p.py) * k;
    lookAtPixel(cx, cy, 2 * Math.atan(t * k) / RAD);
    scheduleRender(350);
  }, { passive: false });

  img.addEventListener('keydown', e => {
    const fov = num('camera.fov'), W = num('camera.width'), H = num('camera.height');
    const step = 0.1;
    let handled = true;
    switch (e.key) {
      case 'ArrowLeft': pushHistory(); lookAtPixel(W * (0.5 - step), H / 2); break;
      case 'ArrowRight': pushHistory(); lookAtPixel(W * (0.5 + step), H / 2); break;
      case 'ArrowUp': pushHistory(); lookAtPixel(W / 2, H / 2 - W * step); break;
      case 'ArrowDown': pushHistory(); lookAtPixel(W / 2, H / 2 + W * step); break;
      case '+': case '=': pushHistory(); setView({ 'camera.fov': clampFov(2 * Math.atan(Math.tan(fov * RAD / 2) / 1.5) / RAD) }); break;
      case '-': case '_': pushHistory(); setView({ 'camera.fov': clampFov(2 * Math.atan(Math.tan(fov * RAD / 2) * 1.5) / RAD) }); break;
      case 'Enter': case ' ': tracePixel({ px: W / 2, py: H / 2, W, H }); break;
      default: handled = false;
    }
    if (handled) { e.preventDefault(); if (e.key !== 'Enter' && e.key !== ' ') scheduleRender(300); }
  });
}
