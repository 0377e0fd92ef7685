// skies.test.mjs — stored sky images: PUT / GET / DELETE round trip, the
// checks before decoding, scenes that name them, ETags that follow their
// content, persistence across a restart, and a cut-off upload leaving nothing.
import assert from 'node:assert/strict';
import { existsSync, readdirSync } from 'node:fs';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';

import { ADMIN, ADMIN_TOKEN, expectProblem, getJson, makePng, metric, rawRequest, startDaemon, tempDir, waitFor } from './helpers.mjs';

let d, dataDir;
before(async () => {
  dataDir = tempDir();
  d = await startDaemon(['--sky-max-bytes', '200000', '--sky-max-side', '512', '--sky-max-pixels', '100000'],
    { dataDir, keepDataDir: true });
});
after(async () => { assert.equal((await d.stop()).code, 0); });

const sky = (r, g, b) => makePng(64, 32, (x, y) => [(x * 4 + r) & 255, (y * 8 + g) & 255, b]);
const put = (name, body, type = 'image/png') =>
  fetch(`${d.url}/v1/skies/${name}`, { method: 'PUT', headers: { 'Content-Type': type, ...ADMIN }, body });
const renderWith = (name, extra = {}, query = '') =>
  fetch(`${d.url}/v1/render.png?camera.width=32&camera.height=18&integrator.method=exact&sky.kind=image&sky.image=${name}${query}`, extra);

describe('sky images', () => {
  test('PUT stores a sky (201), GET returns its bytes, the list shows it', async () => {
    const png = sky(0, 0, 100);
    const res = await put('milkyway', png);
    assert.equal(res.status, 201);
    assert.equal(res.headers.get('location'), '/v1/skies/milkyway');
    const info = await res.json();
    assert.deepEqual([info.name, info.bytes, info.width, info.height], ['milkyway', png.length, 64, 32]);
    const got = await fetch(d.url + '/v1/skies/milkyway');
    assert.equal(got.status, 200);
    assert.equal(got.headers.get('content-type'), 'image/png');
    assert.deepEqual(Buffer.from(await got.arrayBuffer()), png);
    const { body } = await getJson(d.url + '/v1/skies');
    assert.deepEqual(body.stored.map(s => s.name), ['milkyway']);
    assert.ok(existsSync(path.join(dataDir, 'skies', 'milkyway.png')));
  });

  test('a scene names a stored sky; replacing the sky (200) changes the ETag', async () => {
    assert.equal((await put('swap', sky(0, 0, 10))).status, 201);
    const a = await renderWith('swap');
    assert.equal(a.status, 200);
    const etagA = a.headers.get('etag');
    const bytesA = Buffer.from(await a.arrayBuffer());
    assert.equal((await put('swap', sky(120, 60, 200))).status, 200);
    const b = await renderWith('swap', { headers: { 'If-None-Match': etagA } });
    assert.equal(b.status, 200, 'the old ETag must not match the new sky');
    assert.notEqual(b.headers.get('etag'), etagA);
    assert.notDeepEqual(Buffer.from(await b.arrayBuffer()), bytesA);
    const c = await renderWith('swap', { headers: { 'If-None-Match': b.headers.get('etag') } });
    assert.equal(c.status, 304);
  });

  test('a stored sky is decoded once, not once a render; a replaced one once more (issue 12, #7)', async () => {
    const decodes = async () => metric(d.url, 'symray_sky_decodes_total');
    assert.equal((await put('once', sky(1, 2, 3))).status, 201);
    const before = await decodes();
    for (const fov of [31, 32, 33]) {
      const res = await renderWith('once', {}, `&camera.fov=${fov}`);
      assert.equal(res.status, 200);
      await res.arrayBuffer();
    }
    assert.equal(await decodes(), before + 1);
    assert.equal((await put('once', sky(9, 8, 7))).status, 200);
    for (const fov of [34, 35]) await (await renderWith('once', {}, `&camera.fov=${fov}`)).arrayBuffer();
    assert.equal(await decodes(), before + 2);
  });

  test('upload names follow the scene rule: a \'.\' is fine, the file stays in the sky directory', async () => {
    const created = await put('m31.v2', sky(5, 6, 7));
    assert.equal(created.status, 201, await created.clone().text());
    assert.ok(existsSync(path.join(dataDir, 'skies', 'm31.v2.png')));
    assert.equal((await renderWith('m31.v2')).status, 200);
    assert.equal((await fetch(`${d.url}/v1/skies/m31.v2`, { method: 'DELETE', headers: ADMIN })).status, 204);
    const bad = await expectProblem(await put('a..b', sky(0, 0, 0)), 422, { type: 'invalid-sky-name', field: 'name' });
    const { body: api } = await getJson(d.url + '/openapi.json');
    const pattern = api.paths['/v1/skies/{name}'].put.parameters.find(p => p.name === 'name').schema.pattern;
    assert.equal(bad.allowed, pattern);
    const re = new RegExp(pattern);
    for (const ok of ['m31.v2', 'a', 'A_b-c.d', 'x'.repeat(63)]) assert.ok(re.test(ok), ok);
    for (const no of ['a..b', '.a', '-a', 'a/b', 'x'.repeat(64), '']) assert.ok(!re.test(no), no);
  });

  test('DELETE removes a sky (204); then it is unknown to scenes (422) and to GET (404)', async () => {
    assert.equal((await put('gone', sky(1, 2, 3))).status, 201);
    assert.equal((await fetch(`${d.url}/v1/skies/gone`, { method: 'DELETE', headers: ADMIN })).status, 204);
    assert.ok(!existsSync(path.join(dataDir, 'skies', 'gone.png')));
    await expectProblem(await renderWith('gone'), 422, { type: 'unknown-sky', field: 'sky.image' });
    await expectProblem(await fetch(`${d.url}/v1/skies/gone`), 404);
    await expectProblem(await fetch(`${d.url}/v1/skies/gone`, { method: 'DELETE', headers: ADMIN }), 404);
  });

  test('bad uploads: name, content type, signature, size and dimensions are checked', async () => {
    for (const name of ['-dash', '.hidden', 'a..b', 'x'.repeat(64), 'a%20b'])
      await expectProblem(await put(name, sky(0, 0, 0)), 422, { type: 'invalid-sky-name' });
    const dots = await rawRequest(d.url, `PUT /v1/skies/.. HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer ${ADMIN_TOKEN}\r\nContent-Type: image/png\r\n` +
      'Content-Length: 3\r\nConnection: close\r\n\r\nabc');
    assert.match(dots, /^HTTP\/1\.1 422/);
    await expectProblem(await put('..%2Fetc', sky(0, 0, 0)), 404); // two segments: no such route
    await expectProblem(await put('ok', sky(0, 0, 0), 'application/octet-stream'), 415);
    await expectProblem(await put('ok', Buffer.from('GIF89a not a png at all')), 422, { type: 'not-png' });
    const truncated = sky(0, 0, 0).subarray(0, 60);
    await expectProblem(await put('ok', truncated), 422, { type: 'invalid-png' });
    const wide = makePng(600, 2, () => [1, 2, 3]);
    const body = await expectProblem(await put('ok', wide), 422, { type: 'invalid-png' });
    assert.match(body.detail, /sky-max-side/);
    const big = await expectProblem(await put('ok', Buffer.alloc(300000, 1)), 413, { type: 'body-too-large' });
    assert.equal(big.limit.name, 'sky-max-bytes');
    const { body: list } = await getJson(d.url + '/v1/skies');
    assert.ok(!list.stored.some(s => s.name === 'ok'));
  });

  test('an upload cut off mid-body leaves no file', async () => {
    const png = makePng(200, 100, (x, y) => [x & 255, y & 255, (x * y) & 255]);
    const head = `PUT /v1/skies/cutoff HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer ${ADMIN_TOKEN}\r\nContent-Type: image/png\r\nContent-Length: ${png.length}\r\n\r\n`;
    const reply = await rawRequest(d.url, Buffer.concat([Buffer.from(head), png.subarray(0, png.length >> 1)]),
      { closeAfterMs: 200 });
    assert.equal(reply, '');
    await waitFor('the upload place to be free', async () => (await put('after', sky(9, 9, 9))).status === 201, 3000);
    const files = readdirSync(path.join(dataDir, 'skies'));
    assert.ok(!files.some(f => f.includes('cutoff')), files.join(' '));
    const { body } = await getJson(d.url + '/v1/skies');
    assert.ok(!body.stored.some(s => s.name === 'cutoff'));
  });

  test('stored skies survive a restart', async () => {
    const before = await (await renderWith('milkyway')).arrayBuffer();
    assert.equal((await d.stop()).code, 0);
    d = await startDaemon([], { dataDir, keepDataDir: false });
    const { body } = await getJson(d.url + '/v1/skies');
    assert.ok(body.stored.some(s => s.name === 'milkyway' && s.width === 64 && s.height === 32));
    const res = await renderWith('milkyway');
    assert.equal(res.status, 200);
    assert.deepEqual(Buffer.from(await res.arrayBuffer()), Buffer.from(before));
  });

  test('without --data-dir there is no storage: PUT is 403, image scenes 422', async () => {
    const d2 = await startDaemon(['--data-dir', '']);
    try {
      const { body } = await getJson(d2.url + '/v1/skies');
      assert.equal(body.storage, false);
      assert.equal(body.uploads, false);
      const res = await fetch(`${d2.url}/v1/skies/x`, { method: 'PUT', headers: { 'Content-Type': 'image/png', ...ADMIN }, body: sky(0, 0, 0) });
      await expectProblem(res, 403, { type: 'forbidden' });
      await expectProblem(await fetch(`${d2.url}/v1/render.png?sky.kind=image&sky.image=x`), 422, { field: 'sky.image' });
    } finally {
      assert.equal((await d2.stop()).code, 0);
    }
  });
});
