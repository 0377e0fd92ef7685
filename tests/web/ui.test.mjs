/* ui.test.mjs — the web page (web/) in a real browser (browser.mjs: Debian's
 * chromium through playwright-core against a live `symray serve`): loading,
 * rendering, errors, presets, looking around, tracing, uploads, phones.
 * Run: node --test tests/web/ui.test.mjs (environment: browser.mjs).
 */
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import * as browser from './browser.mjs';

const { skip, SHOTS, UPLOAD_TOKEN, makePng } = browser;
let session, base, page, consoleErrors = [];

const imageState = () => browser.imageState(page);
const nextImage = (oldSrc, timeout) => browser.nextImage(page, oldSrc, timeout);
const value = sel => page.$eval(sel, e => e.value);
/* A field's value with every digit (its box shows it rounded). */
const sceneValue = path => page.evaluate(p => window.symray.values[p], path);

before(async () => {
  if (skip) return;
  session = await browser.startSession();
  ({ base, page, consoleErrors } = session);
});

after(async () => { if (session) await session.stop(); });

test('the page loads from the daemon, builds its controls from /openapi.json and shows the default view', { skip }, async () => {
  await page.goto(base + '#rg=1'); /* a hash: the table's defaults, not the page's first view (author.test.mjs) */
  const img = await nextImage('');
  assert.equal(img.w, 640);
  assert.equal(img.h, 360);
  /* Ranges come from the parameter table. */
  assert.equal(await page.$eval('#f-camera-fov', e => e.max), '179.9');
  assert.deepEqual(await page.$$eval('#f-sky-kind option', os => os.map(o => o.value)),
    ['stars', 'bsc', 'four-color', 'grid', 'image', 'uniform']);
  for (const id of ['#f-mode', '#f-output', '#f-integrator-method', '#f-integrator-frame', '#f-integrator-step']) assert.ok(await page.$(id), id);
  /* Every control has a label. */
  const unlabelled = await page.$$eval('#controls input, #controls select', els => els
    .filter(e => e.type !== 'hidden' && !(e.labels && e.labels.length) && !e.getAttribute('aria-label')).map(e => e.id || e.name));
  assert.deepEqual(unlabelled, []);
  assert.match(await value('#embed-url'), /\/v1\/render\.png$/);
});

test('changing a control renders a new image, and the embed URL serves that image', { skip }, async () => {
  const before = await imageState();
  await page.fill('#f-camera-fov', '45');
  const after = await nextImage(before.src);
  assert.notEqual(after.src, before.src);
  assert.ok(after.w > 0);
  const url = await value('#embed-url');
  assert.equal(url, `${base}v1/render.png?camera.fov=45`);
  assert.match(await value('#embed-img'), /^<img src="[^"]+camera\.fov=45" width="640" height="360" style="width: 100%; height: auto" alt="[^"]+">$/);
  assert.match(await value('#embed-curl'), /^curl -o symray\.png '.+camera\.fov=45'$/);
  const res = await fetch(url);
  assert.equal(res.status, 200);
  assert.equal(res.headers.get('content-type'), 'image/png');
  const bytes = Buffer.from(await res.arrayBuffer());
  assert.deepEqual([...bytes.subarray(1, 4)], [0x50, 0x4e, 0x47]); /* "PNG" */
  /* The render time, and the table's error estimate when the service sends one. */
  const info = await page.textContent('#render-info');
  assert.match(info, /rendered in \d/);
  if (res.headers.get('x-table-error')) assert.match(info, /table error ≤ \d/);
  /* The page's state is in its address, so a reload shows the same view. */
  assert.match(page.url(), /#camera\.fov=45$/);
});

test('a change while a render is in flight cancels it: the last scene is the one shown', { skip }, async () => {
  /* Direct tracing of a small image takes about a second: long enough to overlap. */
  let before = await imageState();
  await page.selectOption('#f-mode', 'direct');
  await page.fill('#f-camera-width', '160');
  await page.fill('#f-camera-height', '90');
  await page.waitForFunction(() => !document.querySelector('#busy').hidden, null, { timeout: 10000 });
  for (const fov of ['50', '55']) {
    await page.fill('#f-camera-fov', fov);
    await page.waitForTimeout(700); /* past the debounce: a new request replaces the one in flight */
  }
  await page.fill('#f-camera-fov', '58');
  await page.waitForFunction(() => /camera\.fov=58/.test(document.querySelector('#view').dataset.query || '') &&
    document.querySelector('#busy').hidden, null, { timeout: 60000 });
  assert.equal(await page.isHidden('#message'), true);
  before = await imageState();
  await page.selectOption('#f-mode', 'table');
  await page.fill('#f-camera-width', '640');
  await page.fill('#f-camera-height', '360');
  await page.fill('#f-camera-fov', '45');
  await page.waitForFunction(() => (document.querySelector('#view').dataset.query || '') === 'camera.fov=45' &&
    document.querySelector('#busy').hidden, null, { timeout: 30000 });
});

test('an invalid value shows the service\'s error, naming the field, next to its control', { skip }, async () => {
  await page.fill('#f-camera-fov', '500');
  await page.waitForFunction(() => document.querySelector('#f-camera-fov-error').textContent.includes('camera.fov'), null, { timeout: 15000 });
  const text = await page.textContent('#f-camera-fov-error');
  assert.match(text, /camera\.fov must be greater than 0 and at most 179\.9 degrees \(got 500\)\./);
  assert.equal(await page.getAttribute('#f-camera-fov', 'aria-invalid'), 'true');
  assert.match(await page.textContent('#message'), /camera\.fov/);
  const before = await imageState();
  await page.fill('#f-camera-fov', '60');
  await nextImage(before.src);
  assert.equal(await page.textContent('#f-camera-fov-error'), '');
  assert.equal(await page.getAttribute('#f-camera-fov', 'aria-invalid'), 'false');
  assert.equal(await page.isHidden('#message'), true);
});

test('a rule between two fields (the sky outside the observer) names its field', { skip }, async () => {
  await page.fill('#f-sky-radius', '5');
  await page.waitForFunction(() => /sky\.radius|observer\.r/.test(document.querySelector('#message').textContent), null, { timeout: 15000 });
  assert.match(await page.textContent('#message'), /sky\.radius/);
  const before = await imageState();
  await page.fill('#f-sky-radius', '');
  await nextImage(before.src);
});

test('the presets set their scenes and render them', { skip }, async () => {
  let before = await imageState();
  await page.click('button[data-preset="fig9"]');
  await nextImage(before.src);
  assert.equal(await value('#f-sky-kind'), 'four-color');
  assert.equal(await value('#f-rg'), '0.5');
  assert.equal(await value('#f-integrator-method'), 's4');
  assert.equal(await value('#f-integrator-step'), 'fixed');
  assert.equal(await page.getAttribute('button[data-preset="fig9"]', 'aria-pressed'), 'true');
  await page.screenshot({ path: path.join(SHOTS, 'fig9.png') });

  before = await imageState();
  await page.click('button[data-preset="nested"]');
  await nextImage(before.src);
  const fov = Number(await sceneValue('camera.fov')), yaw = Number(await sceneValue('view.yaw'));
  assert.ok(Math.abs(fov - 60 / Math.exp(Math.PI)) < 1e-6, `fov ${fov}`);
  /* The shadow's edge for r = 20 rg: sin ψ = (3√3/2)/20 · √(1 − 1/20). */
  const edge = Math.asin(1.5 * Math.sqrt(3) / 20 * Math.sqrt(0.95)) * 180 / Math.PI;
  assert.ok(yaw > edge && yaw < edge + fov / 2, `yaw ${yaw}, edge ${edge}`);
  assert.match(await value('#embed-url'), /camera\.forward=/);
});

test('"next nested image" zooms e^π about the shadow\'s edge and "back" returns', { skip }, async () => {
  const fov0 = Number(await sceneValue('camera.fov')), yaw0 = Number(await sceneValue('view.yaw'));
  const edge = Math.asin(1.5 * Math.sqrt(3) / 20 * Math.sqrt(0.95)) * 180 / Math.PI;
  let before = await imageState();
  await page.click('#nested-next');
  await nextImage(before.src);
  const fov1 = Number(await sceneValue('camera.fov')), yaw1 = Number(await sceneValue('view.yaw'));
  assert.ok(Math.abs(fov0 / fov1 - Math.exp(Math.PI)) < 1e-6, `ratio ${fov0 / fov1}`);
  assert.ok(Math.abs((yaw0 - edge) / (yaw1 - edge) - Math.exp(Math.PI)) < 1e-4);
  await page.screenshot({ path: path.join(SHOTS, 'nested.png') });
  before = await imageState();
  await page.click('#back');
  await nextImage(before.src);
  assert.equal(Number(await sceneValue('camera.fov')), fov0);
});

test('clicking a pixel traces its ray with several methods and plots it', { skip }, async () => {
  let before = await imageState();
  await page.click('button[data-preset="default"]');
  await nextImage(before.src);
  before = await imageState();
  await page.selectOption('#f-sky-kind', 'grid');
  await nextImage(before.src);
  const box = await page.locator('#view').boundingBox();
  /* A ray that passes near the hole: just right of the shadow. */
  await page.mouse.click(box.x + box.width * 0.62, box.y + box.height * 0.45);
  await page.waitForFunction(() => document.querySelectorAll('#trace-table tbody tr').length > 5, null, { timeout: 30000 });
  const heads = await page.$$eval('#trace-table thead th', ths => ths.map(t => t.textContent.trim()));
  for (const m of ['kahanli8-grouped', 's4', 'rk4', 'dopri5', 'exact']) assert.ok(heads.includes(m), `${m} in ${heads}`);
  const rows = await page.$$eval('#trace-table tbody tr', trs => Object.fromEntries(trs.map(tr =>
    [tr.querySelector('th').textContent, [...tr.querySelectorAll('td')].map(td => td.textContent)])));
  assert.ok(rows.Fate.every(f => ['escaped', 'captured'].includes(f)), rows.Fate.join());
  assert.ok(rows.Steps[0] !== '0' && rows.Steps[0] !== '—');
  assert.match(await page.textContent('#trace-summary'), /^Pixel \(\d+, \d+\): (escaped|captured)/);
  /* Both plots are drawn: many pixels differ from the background. */
  for (const id of ['#path-plot', '#h-plot']) {
    const lit = await page.$eval(id, c => {
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let k = 0; k < d.length; k += 4) if (d[k] + d[k + 1] + d[k + 2] > 200) n++;
      return n;
    });
    assert.ok(lit > 200, `${id}: ${lit} bright pixels`);
  }
  /* The picture for the README: the view, the ray and the controls at once. */
  await page.setViewportSize({ width: 1366, height: 1560 });
  await page.waitForTimeout(300);
  await page.screenshot({ path: path.join(SHOTS, 'ui.png') });
  await page.setViewportSize({ width: 1366, height: 900 });
});

test('yaw, pitch and roll round-trip through camera.forward and camera.up', { skip }, async () => {
  const worst = await page.evaluate(() => {
    const { viewVectors, viewFromVectors } = window.symray;
    let worst = 0;
    for (const [th, ph] of [[90, 0], [30, 45], [150, -120], [0.5, 10]])
      for (const [yaw, pitch, roll] of [[0, 0, 30], [20, -10, 0], [-135, 60, -170], [5, 85, 45]]) {
        const v = { 'observer.theta': th, 'observer.phi': ph, 'view.yaw': yaw, 'view.pitch': pitch, 'view.roll': roll };
        const w = viewVectors(v), back = viewFromVectors(v, w.forward, w.up);
        worst = Math.max(worst, Math.abs(back.yaw - yaw), Math.abs(back.pitch - pitch), Math.abs(back.roll - roll));
      }
    return worst;
  });
  assert.ok(worst < 1e-9, `worst ${worst} deg`);
});

test('the shadow\'s edge is where the page aims: rays inside it fall in, rays outside escape', { skip }, async () => {
  let before = await imageState();
  await page.click('button[data-preset="default"]');
  await nextImage(before.src);
  const edge = Math.asin(1.5 * Math.sqrt(3) / 20 * Math.sqrt(0.95)) * 180 / Math.PI;
  await page.fill('#f-camera-fov', '0.5');
  for (const [yaw, fate] of [[edge + 0.02, 'escaped'], [edge - 0.02, 'captured']]) {
    before = await imageState();
    await page.fill('#f-view-yaw', String(yaw));
    await nextImage(before.src);
    await page.focus('#view');
    await page.keyboard.press('Enter'); /* traces the centre pixel */
    await page.waitForFunction(f => document.querySelector('#trace-summary').textContent.includes(f), fate, { timeout: 40000 });
  }
  before = await imageState();
  await page.click('button[data-preset="default"]');
  await nextImage(before.src);
});

test('dragging the image looks around, and the keyboard zooms', { skip }, async () => {
  const box = await page.locator('#view').boundingBox();
  let before = await imageState();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width / 2 - 60, box.y + box.height / 2 + 20, { steps: 6 });
  await page.mouse.up();
  await nextImage(before.src);
  assert.ok(Number(await sceneValue('view.yaw')) > 1, 'dragging left turns right');
  assert.ok(Number(await value('#f-view-pitch')) > 0, 'dragging down looks up');
  before = await imageState();
  await page.focus('#view');
  await page.keyboard.press('+');
  await nextImage(before.src);
  assert.ok(Number(await sceneValue('camera.fov')) < 60);
  before = await imageState();
  await page.click('#reset-view');
  await nextImage(before.src);
  assert.equal(Number(await sceneValue('view.yaw')), 0);
});

test('a panorama uploaded from the page becomes the sky, once the page has the upload token', { skip }, async () => {
  const before = await imageState();
  await page.setInputFiles('#sky-file', { name: 'test-sky.png', mimeType: 'image/png', buffer: makePng(128, 64) });
  await page.fill('#sky-name', 'test-sky');
  await page.fill('#sky-token', 'not-the-token-0123456789');
  await page.click('#sky-upload');
  await page.waitForFunction(() => /token is missing or wrong/.test(document.querySelector('#sky-upload-status').textContent), null, { timeout: 15000 });
  await page.fill('#sky-token', UPLOAD_TOKEN);
  await page.click('#sky-upload');
  await page.waitForFunction(() => /Stored/.test(document.querySelector('#sky-upload-status').textContent), null, { timeout: 15000 });
  await nextImage(before.src);
  assert.equal(await value('#f-sky-kind'), 'image');
  assert.equal(await value('#f-sky-image'), 'test-sky');
  assert.match(await value('#embed-url'), /sky\.image=test-sky/);
  const list = await (await fetch(`${base}v1/skies`)).json();
  assert.ok(list.stored.some(s => s.name === 'test-sky'));
});

test('at phone width the page fits the screen and keeps every control', { skip }, async () => {
  await page.setViewportSize({ width: 390, height: 844 });
  await page.waitForTimeout(300);
  const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
  assert.ok(overflow <= 0, `${overflow} px wider than the screen`);
  assert.ok(await page.isVisible('#f-camera-fov'));
  await page.screenshot({ path: path.join(SHOTS, 'phone.png'), fullPage: true });
  await page.setViewportSize({ width: 1366, height: 900 });
});

test('the step τ follows rg and the method until the user types one, as the service does', { skip }, async () => {
  await page.goto(base);
  await nextImage('');
  assert.equal(Number(await value('#f-integrator-tau')), 0.15);
  await page.selectOption('#f-integrator-method', 'rk4');
  assert.equal(Number(await value('#f-integrator-tau')), 0.04);
  assert.doesNotMatch(await value('#embed-url'), /integrator\.tau/);
  await page.selectOption('#f-integrator-method', 'kahanli8-grouped');
  assert.equal(Number(await value('#f-integrator-tau')), 0.15);
  const embedHas = text => page.waitForFunction(t => document.querySelector('#embed-url').value.includes(t), text,
    { timeout: 20000 });
  await page.fill('#f-rg', '0.5');
  assert.equal(Number(await value('#f-integrator-tau')), 0.075);
  await embedHas('rg=0.5');
  assert.doesNotMatch(await value('#embed-url'), /integrator\.tau/); /* the service's own default */
  await page.fill('#f-integrator-tau', '0.015');
  await page.fill('#f-rg', '0.25');
  assert.equal(Number(await value('#f-integrator-tau')), 0.015);
  await embedHas('rg=0.25');
  assert.match(await value('#embed-url'), /integrator\.tau=0\.015/);
});

/* A fresh load with a hash: from a page already at base, goto(base + '#...')
 * is a same-document navigation (no reload, no render). */
async function freshLoad(hash) {
  await page.goto('about:blank');
  await page.goto(base + hash);
}

test('a diagnostic output is traced per pixel and the page says why', { skip }, async () => {
  await freshLoad('#camera.width=160&camera.height=90');
  const first = await nextImage('');
  await page.selectOption('#f-output', 'steps');
  await nextImage(first.src);
  await page.waitForFunction(() => /every pixel traced \(.*per traced ray/.test(document.querySelector('#render-info').textContent),
    null, { timeout: 20000 });
});

test('the moving-eye presets set their motions and render them, looking back as a view', { skip }, async () => {
  await freshLoad('#camera.width=160&camera.height=90');
  let before = await nextImage('');
  await page.click('button[data-preset="orbit6"]');
  before = await nextImage(before.src);
  assert.equal(await value('#f-observer-motion'), 'orbit');
  assert.equal(Number(await value('#f-observer-r')), 6);
  await page.click('button[data-preset="infall"]');
  before = await nextImage(before.src);
  assert.equal(await value('#f-observer-motion'), 'infall');
  assert.equal(Number(await value('#f-observer-r')), 3);
  await page.click('button[data-preset="infall-back"]');
  await nextImage(before.src);
  assert.equal(Number(await value('#f-view-yaw')), 180);
  assert.match(await value('#embed-url'), /observer\.motion=infall/);
  assert.match(await value('#embed-url'), /camera\.forward=/);
  await page.screenshot({ path: path.join(SHOTS, 'infall-back.png') });
});

test('the page logged no console errors', { skip }, () => {
  /* The deliberate 422s and the upload with a wrong token (401) above are
   * answers the page shows, not errors, but chromium logs every failed
   * resource load: only those may appear. */
  const real = consoleErrors.filter(e => !/status of (422|401)/.test(e));
  assert.deepEqual(real, []);
});
