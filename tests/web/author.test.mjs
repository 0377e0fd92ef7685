/* author.test.mjs — the page as an outreach author and a student use it, in
 * a real browser (browser.mjs): the thin disk's controls, presets and trace,
 * embeds that work, the trace plots, words and units, the keyboard, slow
 * work, phones, presets that explain themselves and the first view.
 * Run: node --test tests/web/author.test.mjs (environment: browser.mjs).
 */
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import * as browser from './browser.mjs';

const { skip, SHOTS } = browser;
let session, base, page;

const imageState = () => browser.imageState(page);
const nextImage = (oldSrc, timeout) => browser.nextImage(page, oldSrc, timeout);
const value = sel => page.$eval(sel, e => e.value);
/* A field's value with every digit (its box shows it rounded). */
const sceneValue = path => page.evaluate(p => window.symray.values[p], path);
const shown = sel => page.$eval(sel, e => !e.closest('[hidden]'));

/* Loads the page at `hash` and waits for its first image. */
async function open(hash = '') {
  await page.goto('about:blank');
  await page.goto(base + hash);
  return nextImage('');
}

/* Clicks preset `name` and waits for its image. */
async function preset(name) {
  const before = await imageState();
  await page.click(`button[data-preset="${name}"]`);
  return nextImage(before.src);
}

/* Clicks image point (fx, fy) (fractions of its size) and waits for the trace table. */
async function traceAt(fx, fy) {
  await page.locator('#view').scrollIntoViewIfNeeded();
  const box = await page.locator('#view').boundingBox();
  await page.mouse.click(box.x + box.width * fx, box.y + box.height * fy);
  await page.waitForFunction(() => document.querySelector('#trace-panel').getAttribute('aria-busy') === 'false' &&
    document.querySelectorAll('#trace-table tbody tr').length > 5, null, { timeout: 60000 });
}

/* The trace table as {row label: [cells]}. */
const traceRows = () => page.$$eval('#trace-table tbody tr', trs => Object.fromEntries(trs.map(tr =>
  [tr.querySelector('th').textContent, [...tr.querySelectorAll('td')].map(td => td.textContent)])));

/* How many pixels of canvas `sel` are within `tol` of colour `rgb`. */
const pixelsOf = (sel, rgb, tol = 14) => page.$eval(sel, (c, [rgb, tol]) => {
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  let n = 0;
  for (let k = 0; k < d.length; k += 4)
    if (Math.abs(d[k] - rgb[0]) <= tol && Math.abs(d[k + 1] - rgb[1]) <= tol && Math.abs(d[k + 2] - rgb[2]) <= tol) n++;
  return n;
}, [rgb, tol]);

before(async () => {
  if (skip) return;
  session = await browser.startSession({ log: 'daemon-author.log' });
  ({ base, page } = session);
});

after(async () => { if (session) await session.stop(); });

/* ---------------------------------------------------------------- the disk */

test('the disk\'s controls come from the parameter table and show only with a disk', { skip }, async () => {
  await open();
  const doc = await (await fetch(base + 'openapi.json')).json();
  const table = Object.fromEntries(doc.paths['/v1/render.png'].get.parameters.map(p => [p.name, p.schema]));
  assert.deepEqual(await page.$$eval('#f-disk-kind option', os => os.map(o => o.value)), table['disk.kind'].enum);
  assert.deepEqual(await page.$$eval('#f-disk-emission option', os => os.map(o => o.value)), table['disk.emission'].enum);
  assert.equal(await page.$eval('#f-disk-temperature', e => e.max), String(table['disk.temperature'].maximum));
  assert.equal(await page.$eval('#f-camera-exposure', e => e.min), String(table['camera.exposure'].minimum));
  for (const id of ['#f-disk-inner', '#f-disk-outer', '#f-disk-temperature']) assert.equal(await shown(id), false, id);
  const before = await imageState();
  await page.selectOption('#f-disk-kind', 'thin');
  await nextImage(before.src);
  for (const id of ['#f-disk-inner', '#f-disk-outer', '#f-disk-emission', '#f-disk-temperature', '#f-disk-opacity', '#f-camera-exposure'])
    assert.equal(await shown(id), true, id);
  /* The radii follow rg by the table's rule (x-symray-follows) until typed, and are then not sent. */
  assert.equal(Number(await value('#f-disk-inner')), table['disk.inner']['x-symray-follows'].per_unit);
  await page.fill('#f-rg', '2');
  assert.equal(Number(await value('#f-disk-inner')), 2 * table['disk.inner']['x-symray-follows'].per_unit);
  assert.equal(Number(await value('#f-disk-outer')), 2 * table['disk.outer']['x-symray-follows'].per_unit);
  const query = await page.evaluate(() => window.symray.queryOf(window.symray.values));
  assert.match(query, /(^|&)rg=2(&|$)/);
  assert.doesNotMatch(query, /disk\.inner|disk\.outer/);
});

test('"Thin disk" renders issue 13\'s scene and the page shows the table\'s disk error', { skip }, async () => {
  await open();
  await preset('disk');
  assert.equal(await page.$eval('#view', i => i.dataset.query), 'camera.fov=70&disk.kind=thin&observer.r=30&observer.theta=80');
  const res = await fetch(`${base}v1/render.png?camera.fov=70&disk.kind=thin&observer.r=30&observer.theta=80`);
  const err = parseFloat(res.headers.get('x-disk-error'));
  assert.ok(Number.isFinite(err), 'the service sends X-Disk-Error');
  assert.match(await page.textContent('#render-info'), new RegExp(`disk error ≤ ${err.toExponential(1).replace('+', '\\+')}`));
  await page.screenshot({ path: path.join(SHOTS, 'disk.png') });
});

test('"Photon ring zoom" is the disk zoomed e^π toward the shadow\'s edge', { skip }, async () => {
  await preset('ring');
  assert.equal(await value('#f-disk-kind'), 'thin');
  const fov = Number(await sceneValue('camera.fov')), yaw = Number(await sceneValue('view.yaw'));
  assert.ok(Math.abs(fov - 70 / Math.exp(Math.PI)) < 1e-6, `fov ${fov}`);
  /* The shadow's edge for r = 30 rg: sin ψ = (3√3/2)/30 · √(1 − 1/30). */
  const edge = Math.asin(1.5 * Math.sqrt(3) / 30 * Math.sqrt(29 / 30)) * 180 / Math.PI;
  assert.ok(yaw > edge && yaw < edge + fov / 2, `yaw ${yaw}, edge ${edge}`);
  await page.screenshot({ path: path.join(SHOTS, 'ring.png') });
});

test('a traced ray that meets the disk shows its crossings, on the plot and in the table', { skip }, async () => {
  await preset('disk');
  await traceAt(200 / 640, 200 / 360); /* below the hole, left: the near side of the disk */
  const [, i, j] = /^Pixel \((\d+), (\d+)\)/.exec(await page.textContent('#trace-summary')).map(Number);
  const res = await fetch(base + 'v1/trace', { method: 'POST', headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ disk: { kind: 'thin' }, observer: { r: 30, theta: 80 }, camera: { fov: 70 }, pixel: [i, j], methods: ['exact'], states: 50 }) });
  const exact = (await res.json()).results[0];
  assert.ok(exact.disk_hit, `pixel (${i}, ${j}) meets the disk`);
  const r = exact.disk_hit.r.toPrecision(6).replace(/\.?0+$/, ''), g = exact.disk_hit.g.toPrecision(6).replace(/\.?0+$/, '');
  const rows = await traceRows();
  const col = (await page.$$eval('#trace-table thead th', ths => ths.map(t => t.textContent.trim()))).indexOf('exact') - 1;
  assert.equal(rows['Crossings of the disk plane'][col], `${exact.crossings.length}: ` +
    exact.crossings.map(c => `r ${c.r.toPrecision(6).replace(/\.?0+$/, '')} rg${c.inside ? ' (disk)' : ''}`).join(', '));
  assert.equal(rows['Disk hit r, g, order'][col], `${r} rg, ${g}, ${exact.disk_hit.order}`);
  assert.match(await page.textContent('#trace-summary'), /from the disk at r = [0-9.]+ rg, shifted by g = [0-9.]+ \(image order 0\)/);
  /* The annulus, edge-on, and the hit's white ring are drawn. */
  assert.ok(await pixelsOf('#path-plot', [0xff, 0xbe, 0x6e]) > 20, 'the disk\'s bars');
  assert.ok(await pixelsOf('#path-plot', [255, 255, 255], 4) > 80, 'the hit\'s ring (and the eye)');
  await page.screenshot({ path: path.join(SHOTS, 'disk-trace.png'), fullPage: true });
});

/* ---------------------------------------------------- 1. embeds that work */

test('the embed panel offers only the address of the image on screen: not a refused value, an unrendered sky or a cancelled render', { skip }, async () => {
  await open();
  const url0 = await value('#embed-url');
  assert.equal(url0, `${base}v1/render.png?${await page.$eval('#view', i => i.dataset.query)}`);
  assert.equal(await shown('#embed-differs'), false);
  /* A value the service refuses (422). */
  await page.fill('#f-camera-fov', '500');
  await page.waitForFunction(() => document.querySelector('#f-camera-fov-error').textContent !== '', null, { timeout: 15000 });
  assert.equal(await value('#embed-url'), url0);
  assert.match(await page.textContent('#embed-differs'), /not a scene the service renders: .*camera\.fov/);
  /* A stored sky on a server that has none (422). */
  await page.fill('#f-camera-fov', '60');
  await page.selectOption('#f-sky-kind', 'image');
  await page.waitForFunction(() => /sky\.image/.test(document.querySelector('#embed-differs').textContent), null, { timeout: 15000 });
  assert.equal(await value('#embed-url'), url0);
  const before = await imageState();
  await page.selectOption('#f-sky-kind', 'stars');
  await nextImage(before.src);
  assert.equal(await shown('#embed-differs'), false);
  /* A render of minutes (every pixel traced: a job), cancelled. */
  await page.selectOption('#f-mode', 'direct');
  await page.waitForFunction(() => !document.querySelector('#busy').hidden, null, { timeout: 15000 });
  await page.click('#cancel');
  await page.waitForFunction(() => document.querySelector('#busy').hidden, null, { timeout: 15000 });
  assert.equal(await value('#embed-url'), url0);
  assert.doesNotMatch(await value('#embed-img') + await value('#embed-curl'), /mode=direct/);
});

test('the snippet sizes itself, its alt is the caption, its address is the page\'s own origin, and Download PNG gives the bytes on screen', { skip }, async () => {
  await open('#camera.fov=45');
  const url = await value('#embed-url');
  assert.equal(new URL(url).origin, new URL(base).origin);
  assert.equal(url, `${base}v1/render.png?camera.fov=45`);
  const caption = (await page.textContent('#caption')).trim();
  assert.ok(caption.length > 40, caption);
  const snippet = await value('#embed-img');
  const esc = caption.replace(/&/g, '&amp;').replace(/"/g, '&quot;');
  assert.equal(snippet, `<img src="${url.replace(/&/g, '&amp;')}" width="640" height="360" style="width: 100%; height: auto" alt="${esc}">`);
  assert.equal(await page.getAttribute('#view', 'alt'), caption);
  /* Visitors must reach the address: on 127.0.0.1 they cannot, and the panel says so. */
  assert.match(await page.textContent('#embed-reach'), /this computer only .*visitors of your page cannot reach it/);
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#embed-download')]);
  assert.equal(download.suggestedFilename(), 'symray.png');
  const fs = await import('node:fs');
  const got = fs.readFileSync(await download.path());
  const want = Buffer.from(await (await fetch(url)).arrayBuffer());
  assert.ok(got.equals(want), `download ${got.length} bytes, the URL's ${want.length}`);
});

/* ------------------------------------------------------ 3. the trace plots */

/* CIE L*a*b* of an sRGB colour seen with normal vision ('n') or, by Machado
 * et al.'s (2009) full-severity matrices, protanopia, deuteranopia or tritanopia. */
const VISION = {
  n: [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
  p: [[0.152286, 1.052583, -0.204868], [0.114503, 0.786281, 0.099216], [-0.003882, -0.048116, 1.051998]],
  d: [[0.367322, 0.860646, -0.227968], [0.280085, 0.672501, 0.047413], [-0.011820, 0.042940, 0.968881]],
  t: [[1.255528, -0.076749, -0.178779], [-0.078411, 0.930809, 0.147602], [0.004733, 0.691367, 0.303900]],
};
function labSeen(rgb, kind) {
  const lin = rgb.map(c => { c /= 255; return c <= 0.04045 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4; });
  const [r, g, b] = VISION[kind].map(row => Math.max(0, Math.min(1, row[0] * lin[0] + row[1] * lin[1] + row[2] * lin[2])));
  const f = t => (t > 0.008856 ? Math.cbrt(t) : 7.787 * t + 16 / 116);
  const X = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047, Y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
  const Z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
  return [116 * f(Y) - 16, 500 * (f(X) - f(Y)), 200 * (f(Y) - f(Z))];
}

test('every method of the registry has its own colour, told apart by colour-blind eyes too', { skip }, async () => {
  await open();
  const registry = (await (await fetch(base + 'v1/integrators')).json()).integrators.map(m => m.name);
  const swatches = await page.$$eval('#trace-methods label', ls => ls.map(l => [l.querySelector('input').value,
    getComputedStyle(l.querySelector('.swatch')).backgroundColor.match(/\d+/g).slice(0, 3).map(Number)]));
  assert.deepEqual(swatches.map(s => s[0]), registry);
  for (let a = 0; a < swatches.length; a++) for (let b = a + 1; b < swatches.length; b++)
    for (const kind of Object.keys(VISION)) {
      const [la, lb] = [labSeen(swatches[a][1], kind), labSeen(swatches[b][1], kind)];
      const dE = Math.hypot(la[0] - lb[0], la[1] - lb[1], la[2] - lb[2]);
      assert.ok(dE >= 10, `${swatches[a][0]} and ${swatches[b][0]}: ΔE ${dE.toFixed(1)} (${kind})`);
    }
});

test('after the scene changes the old trace is marked out of date, and "Trace again" traces the view on screen', { skip }, async () => {
  await traceAt(0.62, 0.45);
  assert.equal(await shown('#marker'), true);
  assert.equal(await shown('#trace-stale'), false);
  await preset('fig9');
  assert.equal(await shown('#marker'), false);
  assert.equal(await shown('#trace-stale'), true);
  assert.equal(await page.$eval('#trace-body', b => b.classList.contains('stale')), true);
  await page.click('#trace-again');
  await page.waitForFunction(() => document.querySelector('#trace-stale').hidden &&
    document.querySelector('#trace-panel').getAttribute('aria-busy') === 'false' && /^Pixel/.test(document.querySelector('#trace-summary').textContent),
  null, { timeout: 60000 });
  assert.equal(await shown('#marker'), true);
  assert.equal(await page.$eval('#trace-body', b => b.classList.contains('stale')), false);
  /* The trace is of the scene on screen: its rg is the preset's. */
  assert.match(await page.$eval('#view', i => i.dataset.query), /rg=0\.5/);
});

/* --------------------------------------------------- 4. words and units */

test('choices show the parameter table\'s names for them, lengths say rg, and a ray\'s reason is a phrase', { skip }, async () => {
  await open();
  const doc = await (await fetch(base + 'openapi.json')).json();
  const table = Object.fromEntries(doc.paths['/v1/render.png'].get.parameters.map(p => [p.name, p.schema]));
  for (const path of ['sky.kind', 'mode', 'output', 'disk.emission']) {
    const id = '#f-' + path.replace(/\./g, '-');
    const shownNames = await page.$$eval(`${id} option`, os => Object.fromEntries(os.map(o => [o.value, o.textContent])));
    assert.deepEqual(shownNames, table[path]['x-symray-labels'], path);
  }
  assert.equal(table['sky.kind']['x-symray-labels'].bsc, 'Bright Star Catalogue');
  assert.deepEqual(table.mode['x-symray-labels'], { table: 'Deflection table', direct: 'Every pixel traced' });
  assert.equal(await page.textContent('#f-observer-r-unit'), 'rg');
  await page.fill('#f-rg', '0.5');
  assert.equal(await page.textContent('#f-observer-r-unit'), '= 40 rg');
  await page.fill('#f-rg', '1');
  await nextImage((await imageState()).src).catch(() => {});
  await traceAt(0.62, 0.45);
  const rows = await traceRows();
  assert.ok(rows['Why it stopped'].every(t => / /.test(t) && !/_/.test(t)), rows['Why it stopped'].join(' | '));
  assert.ok(rows['Impact parameter b'].every(t => / rg$/.test(t)), rows['Impact parameter b'].join());
  assert.ok(rows['Closest approach r_min'].every(t => t === '—' || / rg$/.test(t)), rows['Closest approach r_min'].join());
});

test('typing "abc" in a number box is an error under it, and the image stays', { skip }, async () => {
  await open();
  const before = await imageState();
  await page.fill('#f-camera-fov', 'abc');
  assert.match(await page.textContent('#f-camera-fov-error'), /“abc” is not a number\./);
  assert.equal(await page.getAttribute('#f-camera-fov', 'aria-invalid'), 'true');
  await page.waitForTimeout(900); /* past the debounce: nothing is sent */
  assert.equal((await imageState()).src, before.src);
  assert.equal(await sceneValue('camera.fov'), '60');
  await page.fill('#f-camera-fov', '');
  assert.match(await page.textContent('#f-camera-fov-error'), /type a number/);
  await page.fill('#f-camera-fov', '60');
  assert.equal(await page.textContent('#f-camera-fov-error'), '');
});

test('a rule between fields is said with its values, and a range in words, each as a sentence', { skip }, async () => {
  const errorOf = async (id, text) => {
    await page.fill(id, text);
    await page.waitForFunction(sel => document.querySelector(sel).textContent !== '', id + '-error', { timeout: 15000 });
    return page.textContent(id + '-error');
  };
  await open();
  const rule = await errorOf('#f-observer-r', '0.5');
  assert.match(rule, /observer\.r must be greater than rg = 1 \(got 0\.5\)\.$/);
  assert.doesNotMatch(rule, /Allowed:/);
  let before = await imageState();
  await page.fill('#f-observer-r', '20');
  await nextImage(before.src);
  const range = await errorOf('#f-camera-fov', '500');
  assert.match(range, /camera\.fov must be greater than 0 and at most 179\.9 degrees \(got 500\)\.$/);
  assert.doesNotMatch(range, /Allowed:|\(0, 179\.9\]/);
  before = await imageState();
  await page.fill('#f-camera-fov', '60');
  await nextImage(before.src).catch(() => {});
});

test('number boxes show rounded values while the scene keeps every digit', { skip }, async () => {
  await preset('nested');
  const yaw = await sceneValue('view.yaw');
  assert.ok(yaw.replace(/^-?\d+\./, '').length > 6, yaw);
  assert.match(await value('#f-view-yaw'), /^\d+\.\d{1,4}$/); /* a thousandth of the 2.6° view */
  assert.match(await value('#f-camera-fov'), /^\d+\.\d{1,5}$/);
  assert.ok(Math.abs(Number(await value('#f-view-yaw')) - Number(yaw)) < 1e-3);
});

test('help is whole, and shows under the pointer and on a tap of its "?"', { skip }, async () => {
  const help = await page.textContent('#f-output-help');
  assert.match(help, /needs a disk\)\.$/);
  assert.equal(await page.isVisible('#f-camera-samples-help'), false);
  await page.hover('.field[data-path="camera.samples"] label');
  assert.equal(await page.isVisible('#f-camera-samples-help'), true);
  await page.mouse.move(0, 0);
  await page.click('.field[data-path="mode"] .help-toggle');
  await page.mouse.move(0, 0);
  assert.equal(await page.isVisible('#f-mode-help'), true);
  assert.equal(await page.getAttribute('.field[data-path="mode"] .help-toggle', 'aria-expanded'), 'true');
});

/* ------------------------------------------- 7. keyboard and small touches */

test('the scene\'s controls come right after the view in the tab order, before the ray\'s and the embed panel\'s', { skip }, async () => {
  await open();
  await page.evaluate(() => { document.activeElement && document.activeElement.blur(); window.scrollTo(0, 0); });
  const stops = [];
  for (let n = 0; n < 40; n++) {
    await page.keyboard.press('Tab');
    const where = await page.evaluate(() => {
      const a = document.activeElement;
      return { id: a.id || a.tagName, inControls: !!a.closest('#controls'), inPanels: !!a.closest('.panels'),
        before: !!a.closest('.top, .stage') || a.classList.contains('skip') };
    });
    stops.push(where);
    if (where.inControls) break;
  }
  const first = stops.findIndex(s => s.inControls);
  assert.ok(first >= 0, stops.map(s => s.id).join());
  /* Before it: only the skip link, the presets, the image and its toolbar. */
  assert.ok(stops.slice(0, first).every(s => s.before), `the first scene control is tab stop ${first + 1}: ${stops.map(s => s.id).join(' ')}`);
  assert.ok(await page.evaluate(() => document.activeElement.matches('input, select')), 'the first stop in the controls is a field');
  assert.ok(!stops.some(s => s.inPanels), stops.map(s => s.id).join());
});

test('Esc leaves Zoom-box mode, the Size menu shows the size, and "Copied" reads Copy again', { skip }, async () => {
  await page.click('#box-zoom');
  assert.equal(await page.getAttribute('#box-zoom', 'aria-pressed'), 'true');
  await page.keyboard.press('Escape');
  assert.equal(await page.getAttribute('#box-zoom', 'aria-pressed'), 'false');
  assert.equal(await value('#size-preset'), '640x360');
  await page.fill('#f-camera-width', '700');
  assert.equal(await value('#size-preset'), '700x360');
  assert.equal(await page.$eval('#size-preset', s => s.selectedOptions[0].textContent), '700 × 360');
  await page.fill('#f-camera-width', '640');
  const copy = page.locator('button.copy[data-copy="embed-url"]');
  await copy.click();
  /* the label changes once the clipboard has the text (an await): wait for it, not a fixed instant */
  await page.waitForFunction(() => document.querySelector('button.copy[data-copy="embed-url"]').textContent === 'Copied',
    null, { timeout: 1000 });
  await page.waitForTimeout(1800);
  assert.equal(await copy.textContent(), 'Copy');
});

test('the alt text says what is on screen: a diagnostic map, and still the image shown after a refused request', { skip }, async () => {
  await open('#output=status&camera.width=160&camera.height=90');
  const alt = await page.getAttribute('#view', 'alt');
  assert.match(alt, /diagnostic map/);
  assert.doesNotMatch(alt, /four-colou?r/i);
  await open();
  const shownAlt = await page.getAttribute('#view', 'alt');
  assert.match(shownAlt, /Star field/);
  await page.selectOption('#f-sky-kind', 'image'); /* no stored skies: refused */
  await page.waitForFunction(() => !document.querySelector('#message').hidden, null, { timeout: 15000 });
  assert.equal(await page.getAttribute('#view', 'alt'), shownAlt);
});

/* ------------------------------------------------------------ 6. phones */

test('on a phone a tap traces the ray and its results show under the image; the hints speak of taps', { skip }, async () => {
  const phone = await session.browser.newContext({ viewport: { width: 390, height: 844 }, hasTouch: true, isMobile: true });
  const p = await phone.newPage();
  try {
    await p.goto(base);
    await browser.nextImage(p, '');
    const hint = await p.textContent('#view-hint');
    assert.match(hint, /tap a pixel/);
    assert.doesNotMatch(hint, /Shift|click/i);
    const box = await p.locator('#view').boundingBox();
    await p.touchscreen.tap(box.x + box.width * 0.62, box.y + box.height * 0.45);
    await p.waitForFunction(() => /^Pixel/.test(document.querySelector('#trace-summary').textContent), null, { timeout: 60000 });
    await p.waitForTimeout(800); /* the smooth scroll */
    const r = await p.$eval('#trace-summary', e => { const b = e.getBoundingClientRect(); return { top: b.top, bottom: b.bottom }; });
    assert.ok(r.top > -2 && r.top < 844, `the results at ${r.top} px, the screen 844 px tall`);
    /* The ray and the embed panel come before the controls. */
    const tops = await p.evaluate(() => ['#trace-panel', '#embed', '#controls'].map(s => document.querySelector(s).getBoundingClientRect().top));
    assert.ok(tops[0] < tops[2] && tops[1] < tops[2], tops.join());
    const overflow = await p.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
    assert.ok(overflow <= 0, `${overflow} px wider than the screen`);
    await p.evaluate(() => window.scrollTo(0, 0));
    await p.screenshot({ path: path.join(SHOTS, 'first-view-phone.png') });
  } finally {
    await phone.close();
  }
});

/* ------------------------------------------------- 5. slow work is announced */

test('a slow render is announced with the estimate, shows its percentage and time left, and Cancel restores the view', { skip }, async () => {
  await open();
  const before = await imageState();
  const est = await (await fetch(`${base}v1/estimate?mode=direct`)).json();
  assert.ok(est.seconds > 2, `the estimate of a direct render: ${est.seconds} s`); /* slow on any machine this runs on */
  await page.selectOption('#f-mode', 'direct');
  await page.waitForFunction(() => /estimate.*about \d/.test(document.querySelector('#busy-text').textContent), null, { timeout: 15000 });
  await page.waitForFunction(() => /\d+ % · about .* left/.test(document.querySelector('#busy-text').textContent), null, { timeout: 60000 });
  await page.click('#cancel');
  assert.equal(await value('#f-mode'), 'table');
  assert.equal(await sceneValue('mode'), 'table');
  assert.equal((await imageState()).src, before.src);
  assert.equal(await page.$eval('#view', i => i.classList.contains('stale')), false);
  assert.doesNotMatch(page.url(), /mode=direct/);
  assert.equal(await shown('#embed-differs'), false);
  /* A diagnostic output says that it traces every pixel, before it does. */
  await page.selectOption('#f-output', 'steps');
  await page.waitForFunction(() => /traces every pixel/.test(document.querySelector('#busy-text').textContent), null, { timeout: 15000 });
  await page.click('#cancel');
  assert.equal(await value('#f-output'), 'image');
});

/* --------------------------------------------- 9. presets explain themselves */

test('a preset says what it shows and the settings it stands for; "Paper Fig. 6" says it is the default scene scaled', { skip }, async () => {
  await open();
  const fig6 = await preset('fig6');
  const note = await page.textContent('#preset-note');
  assert.match(note, /Fig\. 6/);
  assert.match(note, /same as Defaults/);
  for (const s of ['rg = 0.5', 'observer.r = 10', 'integrator.method = s4', 'integrator.step = Fixed step', 'integrator.tau = 0.01'])
    assert.ok(note.includes(s), `${s} in: ${note}`);
  /* And it is so: the two images have the same pixels (their PNGs differ only in the scene they carry). */
  const pixelsOfView = () => page.$eval('#view', i => {
    const c = document.createElement('canvas');
    c.width = i.naturalWidth; c.height = i.naturalHeight;
    const g = c.getContext('2d');
    g.drawImage(i, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let h = 0;
    for (let k = 0; k < d.length; k++) h = (h * 31 + d[k]) >>> 0;
    return `${c.width}x${c.height}:${h}`;
  });
  const a = await pixelsOfView();
  await page.click('button[data-preset="default"]');
  await nextImage(fig6.src);
  assert.equal(await pixelsOfView(), a);
  assert.match(await page.textContent('#preset-note'), /defaults/);
  for (const name of ['fig9', 'nested', 'disk', 'ring']) {
    await preset(name);
    assert.ok((await page.textContent('#preset-note')).length > 80, name);
  }
});

/* ------------------------------------------------------ 2. the first view */

/* Mean luma (Rec. 709 of the 8-bit values) of the image on screen, and that
 * of the ring 1.0-1.3 shadow radii from the centre less that inside 0.9 of
 * it (the shadow's contrast), as scripts/view-stats.mjs measures them. */
const viewStats = () => page.evaluate(() => {
  const i = document.querySelector('#view'), v = window.symray.values;
  const c = document.createElement('canvas');
  c.width = i.naturalWidth; c.height = i.naturalHeight;
  const g = c.getContext('2d');
  g.drawImage(i, 0, 0);
  const d = g.getImageData(0, 0, c.width, c.height).data;
  const psi = window.symray.shadowRadius(v) * Math.PI / 180;
  const focal = (c.width / 2) / Math.tan(Number(v['camera.fov']) * Math.PI / 360);
  let sum = 0, inS = 0, nIn = 0, ring = 0, nRing = 0;
  for (let y = 0; y < c.height; y++) for (let x = 0; x < c.width; x++) {
    const k = 4 * (y * c.width + x), L = 0.2126 * d[k] + 0.7152 * d[k + 1] + 0.0722 * d[k + 2];
    sum += L;
    const a = Math.atan(Math.hypot(x + 0.5 - c.width / 2, y + 0.5 - c.height / 2) / focal);
    if (a < 0.9 * psi) { inS += L; nIn++; } else if (a >= psi && a <= 1.3 * psi) { ring += L; nRing++; }
  }
  return { mean: sum / (c.width * c.height), contrast: ring / nRing - inS / nIn };
});

test('the first view reads at a glance: bright enough, the ring standing out from the shadow, and a caption saying what it is', { skip }, async () => {
  await open();
  const first = await viewStats();
  const caption = await page.textContent('#caption');
  assert.match(caption, /from 20 rg/);
  assert.match(caption, /shadow/);
  assert.match(caption, /photon ring/);
  await open('#rg=1'); /* the table's defaults, as before the page had a first view */
  const plain = await viewStats();
  console.log(`first view: mean luma ${first.mean.toFixed(2)}, shadow contrast ${first.contrast.toFixed(2)}; ` +
    `the table's defaults: ${plain.mean.toFixed(2)}, ${plain.contrast.toFixed(2)} (of 255)`);
  assert.ok(first.mean >= 20, `mean luma ${first.mean}`);
  assert.ok(first.contrast >= 20, `shadow contrast ${first.contrast}`);
  assert.ok(first.mean > 10 * plain.mean);
  await open();
  await page.screenshot({ path: path.join(SHOTS, 'first-view.png') });
});

/* ------------------------------------------- the pictures in docs/ (README) */

test('every method ticked traces one ray, one colour each; the embed panel offers the view (screenshots for docs/)', { skip }, async () => {
  await open();
  for (const cb of await page.$$('#trace-methods input:not(:checked):not(:disabled)')) await cb.check();
  await traceAt(0.62, 0.45);
  const registry = (await (await fetch(base + 'v1/integrators')).json()).integrators.map(m => m.name);
  await page.waitForFunction(n => document.querySelectorAll('#trace-table thead th').length === n + 1, registry.length, { timeout: 60000 });
  await page.locator('#trace-panel').screenshot({ path: path.join(SHOTS, 'trace-every-method.png') });
  await page.locator('#embed').screenshot({ path: path.join(SHOTS, 'embed-panel.png') });
});

test('a status map has a key naming each of its legend\'s colours and why those rays ended; a diagnostic\'s key says what its legend shows and in what scale', { skip }, async () => {
  await open('#output=status&camera.width=160&camera.height=90');
  const doc = await (await fetch(base + 'openapi.json')).json();
  const reasons = doc['x-symray-ray-reasons'];
  assert.equal(doc['x-symray-legends'].hamiltonian, 'log10 |H|');
  assert.match(await page.textContent('#status-key .hint'), new RegExp(`legend at the image's foot: ${doc['x-symray-legends'].status}`));
  const tail = reasons.find(r => r.name === 'tail');
  assert.ok(tail && /^#[0-9a-f]{6}$/.test(tail.colour) && !/_/.test(tail.text), JSON.stringify(tail));
  assert.equal(await shown('#status-key'), true);
  const items = await page.$$eval('#status-key li', lis => lis.map(li => [li.querySelector('b').textContent.trim(),
    getComputedStyle(li.querySelector('.swatch')).backgroundColor, li.textContent]));
  assert.equal(items.length, reasons.length);
  const row = items.find(i => i[0] === 'tail');
  const hex = tail.colour.slice(1).match(/../g).map(h => parseInt(h, 16)).join(', ');
  assert.equal(row[1], `rgb(${hex})`);
  assert.ok(row[2].includes(tail.text));
  assert.ok(items.some(i => i[0] === 'photon sphere'), 'names are words, not codes');
  await open('#output=steps&camera.width=64&camera.height=36');
  assert.equal(await shown('#status-key'), true);
  assert.match(await page.textContent('#status-key'), /log10 steps/);
  await open();
  assert.equal(await shown('#status-key'), false);
});

/* ------------------------------------------------------ 8. picture quality */

/* The image on screen as {w, h, d: RGBA bytes}. */
const viewPixels = () => page.evaluate(() => {
  const i = document.querySelector('#view');
  const c = document.createElement('canvas');
  c.width = i.naturalWidth; c.height = i.naturalHeight;
  const g = c.getContext('2d');
  g.drawImage(i, 0, 0);
  return { w: c.width, h: c.height, d: Array.from(g.getImageData(0, 0, c.width, c.height).data) };
});

/* The grid's line pixels (at least 0.4 of the way from its background to
 * its ink) between 1.02 and 2 shadow radii of the centre, cut into
 * 8-connected fragments: how many, and how many are dots of <= 3 pixels. */
function lineFragments({ w, h, d }, shadowDeg, fovDeg) {
  const lum = k => 0.2126 * d[k] + 0.7152 * d[k + 1] + 0.0722 * d[k + 2];
  const back = 0.2126 * 5.1 + 0.7152 * 6.12 + 0.0722 * 11.5, ink = 0.2126 * 204 + 0.7152 * 209.1 + 0.0722 * 219.3;
  const R = Math.tan(shadowDeg * Math.PI / 180) / Math.tan(fovDeg * Math.PI / 360) * w / 2;
  const on = new Uint8Array(w * h);
  for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) {
    const r = Math.hypot(x + 0.5 - w / 2, y + 0.5 - h / 2);
    on[y * w + x] = r > 1.02 * R && r < 2 * R && (lum(4 * (y * w + x)) - back) / (ink - back) >= 0.4 ? 1 : 0;
  }
  let fragments = 0, dots = 0;
  for (let p = 0; p < w * h; p++) {
    if (on[p] !== 1) continue;
    let n = 0;
    const stack = [p];
    on[p] = 2;
    while (stack.length) {
      const q = stack.pop(), x = q % w, y = (q - x) / w;
      n++;
      for (let dy = -1; dy <= 1; dy++) for (let dx = -1; dx <= 1; dx++) {
        const u = x + dx, v = y + dy, k = v * w + u;
        if (u >= 0 && u < w && v >= 0 && v < h && on[k] === 1) { on[k] = 2; stack.push(k); }
      }
    }
    fragments++;
    if (n <= 3) dots++;
  }
  return { fragments, dots };
}

/* The commonest colour of the four-colour sky's yellow quadrant on screen. */
function commonestYellow({ d }) {
  const count = new Map();
  for (let k = 0; k < d.length; k += 4)
    if (d[k] > 100 && d[k + 1] > 90 && d[k + 2] < 80 && d[k] > 2 * d[k + 2]) {
      const key = `${d[k]},${d[k + 1]},${d[k + 2]}`;
      count.set(key, (count.get(key) || 0) + 1);
    }
  return [...count].sort((a, b) => b[1] - a[1])[0][0].split(',').map(Number);
}

test('at samples = 1 the grid\'s lensed lines are unbroken, and deep "Next nested image" frames keep the top level\'s colours', { skip }, async () => {
  await open('#sky.kind=grid');
  assert.equal(await sceneValue('camera.samples'), '1');
  const v = await page.evaluate(() => window.symray.values);
  const grid = lineFragments(await viewPixels(), await page.evaluate(() => window.symray.shadowRadius(window.symray.values)),
    Number(v['camera.fov']));
  console.log(`grid at samples = 1, 1.02-2 shadow radii: ${grid.fragments} line fragments, ${grid.dots} dots (a fixed 0.3° line: 814 and 724)`);
  assert.ok(grid.fragments <= 150 && grid.dots <= 100, JSON.stringify(grid));
  await open('#sky.kind=four-color');
  const top = commonestYellow(await viewPixels());
  let shown = await preset('nested');
  for (let k = 0; k < 2; k++) { /* rungs 2 and 3: the view 23 and 535 times closer than the preset's */
    await page.click('#nested-next');
    shown = await nextImage(shown.src);
  }
  const deep = commonestYellow(await viewPixels());
  console.log(`yellow band: top level (${top}), two "Next nested image" deeper (${deep}) (a fixed 0.3° line: 171, 150, 29)`);
  for (let c = 0; c < 3; c++) assert.ok(Math.abs(deep[c] - top[c]) <= 0.03 * top[c] + 1, `${deep} against ${top}`);
});

/* ---------------------------------------------------------------- films */

test('the Film panel\'s presets play as <img>s of the service\'s WebP, each with its own <img> snippet', { skip }, async () => {
  await open('#camera.width=96&camera.height=54');
  await page.fill('#f-animation-frames', '4');
  for (const [name, path] of [['orbit', 'orbit'], ['fall', 'infall'], ['zoom', 'zoom']]) {
    const before = await page.$eval('#film-view', img => img.src);
    await page.click(`button[data-film-preset="${name}"]`);
    await page.waitForFunction(old => { const img = document.querySelector('#film-view');
      return !img.hidden && img.src !== old && img.complete && img.naturalWidth > 0; }, before, { timeout: 120000 });
    assert.equal(await page.$eval('#film-view', img => img.naturalWidth), 96);
    const snippet = await value('#film-embed');
    const url = /src="([^"]+)"/.exec(snippet)[1];
    assert.ok(url.startsWith(base + 'v1/animation.webp?'), url);
    assert.ok(path === 'orbit' ? !url.includes('animation.path=') : url.includes(`animation.path=${path}`), url);
    const res = await fetch(url);
    assert.equal(res.status, 200);
    assert.equal(res.headers.get('content-type'), 'image/webp');
  }
  assert.deepEqual(session.consoleErrors.filter(e => !/status of 4\d\d/.test(e)), []);
});
