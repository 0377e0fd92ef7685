// render.test.mjs — GET /v1/render.png and POST /v1/render: PNG bytes,
// canonical URL, ETag / 304 / cache, and every error class of a scene with
// its status and problem body.
import assert from 'node:assert/strict';
import { after, before, describe, test } from 'node:test';

import { expectProblem, fastQuery, metric, postJson, pngSize, sceneHasMode, startDaemon } from './helpers.mjs';

let d;
before(async () => {
  d = await startDaemon(['--max-body', '2048', '--max-pixels', '100000', '--max-samples', '3', '--max-steps', '1000000',
    '--max-cost', '5e7', '--max-age', '3600']);
});
after(async () => { assert.equal((await d.stop()).code, 0); });

const render = q => fetch(`${d.url}/v1/render.png?${q}`);

describe('GET /v1/render.png', () => {
  test('renders the query scene to a PNG of its size', async () => {
    const res = await render(fastQuery('&camera.fov=45&sky.kind=four-color'));
    assert.equal(res.status, 200);
    assert.equal(res.headers.get('content-type'), 'image/png');
    assert.deepEqual(pngSize(Buffer.from(await res.arrayBuffer())), { width: 64, height: 36 });
    assert.equal(res.headers.get('cache-control'), 'public, max-age=3600');
    assert.match(res.headers.get('server-timing'), /render;dur=[0-9.]+/);
  });

  test('a render says its worst ray error estimate in X-Error-Estimate, direct and table alike', async () => {
    for (const mode of ['direct', 'table']) {
      const res = await render(`camera.width=32&camera.height=18&mode=${mode}`);
      assert.equal(res.status, 200, mode);
      const e = Number(res.headers.get('x-error-estimate'));
      assert.ok(e > 0 && e < 1e-4, `${mode}: ${res.headers.get('x-error-estimate')}`);
      await res.arrayBuffer();
    }
  });

  test('the diagnostic outputs render direct, and the headers say so and why', async () => {
    for (const output of ['steps', 'hamiltonian', 'error', 'status']) {
      const res = await render(`camera.width=48&camera.height=27&output=${output}`);
      assert.equal(res.status, 200, output);
      assert.equal(res.headers.get('content-type'), 'image/png');
      assert.deepEqual(pngSize(Buffer.from(await res.arrayBuffer())), { width: 48, height: 27 });
      if (!(await sceneHasMode(d.url))) continue; /* a build without tables has no mode */
      assert.equal(res.headers.get('x-symray-mode'), 'direct', output);
      assert.match(res.headers.get('x-symray-mode-reason'), /per traced ray/, output);
      assert.ok(Number(res.headers.get('x-symray-steps')) > 0, output);
    }
    if (!(await sceneHasMode(d.url))) return;
    const table = await render('camera.width=48&camera.height=27');
    assert.equal(table.headers.get('x-symray-mode'), 'table');
    assert.equal(table.headers.get('x-symray-mode-reason'), null);
    const global = await render('camera.width=48&camera.height=27&integrator.frame=global&integrator.method=rk4');
    assert.equal(global.status, 200);
    assert.match(global.headers.get('x-symray-mode-reason'), /orbit plane/);
  });

  test('the default scene renders with no parameters at all', async () => {
    const d2 = await startDaemon([]);
    try {
      const res = await fetch(`${d2.url}/v1/render.png?integrator.method=exact`);
      assert.equal(res.status, 200);
      assert.deepEqual(pngSize(Buffer.from(await res.arrayBuffer())), { width: 640, height: 360 });
    } finally { assert.equal((await d2.stop()).code, 0); }
  });

  test('Content-Location is canonical: sorted, defaults dropped, one spelling per scene', async () => {
    const a = await render('integrator.method=exact&camera.width=64&camera.fov=60&camera.height=36&observer.r=12.0');
    const b = await render('observer.r=12&camera.height=36&integrator.method=exact&camera.width=64');
    const want = '/v1/render.png?camera.height=36&camera.width=64&integrator.method=exact&observer.r=12';
    assert.equal(a.headers.get('content-location'), want);
    assert.equal(b.headers.get('content-location'), want);
    assert.equal(a.headers.get('etag'), b.headers.get('etag'));
    const same = await fetch(d.url + want);
    assert.equal(same.headers.get('etag'), a.headers.get('etag'));
    assert.deepEqual(Buffer.from(await a.arrayBuffer()), Buffer.from(await same.arrayBuffer()));
    await b.arrayBuffer();
  });

  test('vectors are comma-separated, inf is infinity, values are URL-decoded', async () => {
    const res = await render(fastQuery('&camera.forward=-1,0.2,0&sky.radius=inf&sky.kind=%67rid'));
    assert.equal(res.status, 200, await res.clone().text());
    assert.equal(res.headers.get('content-location'),
      '/v1/render.png?camera.forward=-1,0.2,0&camera.height=36&camera.width=64&integrator.method=exact&sky.kind=grid');
    await res.arrayBuffer();
  });

  test('a repeated parameter: 400 naming it, as a repeated JSON key is', async () => {
    const body = await expectProblem(await render(fastQuery('&camera.width=640&camera.width=320')), 400,
      { type: 'malformed-query', field: 'camera.width' });
    assert.match(body.detail, /camera\.width.*more than once/);
    await expectProblem(await render(fastQuery('&camera.fov=30&camera.fov=30')), 400, { field: 'camera.fov' });
  });
});

describe('caching', () => {
  test('identical requests give identical bytes and ETag; the second is a cache hit', async () => {
    const q = fastQuery('&camera.fov=33');
    const a = await render(q), b = await render(q);
    assert.equal(a.headers.get('x-cache'), 'miss');
    assert.equal(b.headers.get('x-cache'), 'hit');
    assert.match(a.headers.get('etag'), /^"sr-[0-9a-f]{16}"$/);
    assert.equal(a.headers.get('etag'), b.headers.get('etag'));
    assert.deepEqual(Buffer.from(await a.arrayBuffer()), Buffer.from(await b.arrayBuffer()));
  });

  test('If-None-Match gives 304 with the ETag and renders nothing', async () => {
    const q = fastQuery('&camera.fov=34');
    const a = await render(q);
    const etag = a.headers.get('etag');
    await a.arrayBuffer();
    const renders = await metric(d.url, 'symray_render_duration_seconds_count');
    const hits = await metric(d.url, 'symray_cache_hits_total');
    for (const inm of [etag, `W/${etag}`, `"other", ${etag}`, '*']) {
      const res = await fetch(`${d.url}/v1/render.png?${q}`, { headers: { 'If-None-Match': inm } });
      assert.equal(res.status, 304, inm);
      assert.equal(res.headers.get('etag'), etag);
      assert.equal(res.headers.get('cache-control'), 'public, max-age=3600');
    }
    assert.equal(await metric(d.url, 'symray_render_duration_seconds_count'), renders);
    assert.equal(await metric(d.url, 'symray_cache_hits_total'), hits);
    const other = await fetch(`${d.url}/v1/render.png?${q}`, { headers: { 'If-None-Match': '"sr-0000000000000000"' } });
    assert.equal(other.status, 200);
    await other.arrayBuffer();
  });

  test('a different scene has a different ETag', async () => {
    const a = await render(fastQuery('&camera.fov=35')), b = await render(fastQuery('&camera.fov=36'));
    assert.notEqual(a.headers.get('etag'), b.headers.get('etag'));
    await a.arrayBuffer(); await b.arrayBuffer();
  });
});

describe('POST /v1/render', () => {
  test('the JSON scene renders to the same bytes and ETag as its GET', async () => {
    const scene = { camera: { width: 64, height: 36, fov: 50 }, integrator: { method: 'exact' }, sky: { kind: 'grid' } };
    const post = await postJson(d.url + '/v1/render', scene);
    assert.equal(post.status, 200);
    assert.equal(post.headers.get('content-type'), 'image/png');
    const canonical = post.headers.get('content-location');
    assert.equal(canonical, '/v1/render.png?camera.fov=50&camera.height=36&camera.width=64&integrator.method=exact&sky.kind=grid');
    const get = await fetch(d.url + canonical);
    assert.equal(get.headers.get('etag'), post.headers.get('etag'));
    assert.deepEqual(Buffer.from(await post.arrayBuffer()), Buffer.from(await get.arrayBuffer()));
  });

  test('charset parameters on the content type are fine', async () => {
    const res = await postJson(d.url + '/v1/render', { camera: { width: 8, height: 8 }, integrator: { method: 'exact' } },
      { 'Content-Type': 'application/json; charset=utf-8' });
    assert.equal(res.status, 200);
    await res.arrayBuffer();
  });
});

describe('scene errors are problems naming the field and the rule', () => {
  test('unknown field (JSON and query): 422', async () => {
    const body = await expectProblem(await postJson(d.url + '/v1/render', { camera: { zoom: 2 } }), 422,
      { type: 'unknown-field', field: 'camera.zoom' });
    assert.match(body.detail, /camera\.zoom/);
    await expectProblem(await render('camera.zoom=2'), 422, { type: 'unknown-field', field: 'camera.zoom' });
    await expectProblem(await render('_=123'), 422, { type: 'unknown-field' });
  });

  test('wrong type: 422 with the allowed range', async () => {
    const body = await expectProblem(await postJson(d.url + '/v1/render', { camera: { fov: 'wide' } }), 422,
      { type: 'wrong-type', field: 'camera.fov' });
    assert.equal(body.pointer, '/camera/fov');
    assert.equal(body.allowed, '(0, 179.9]');
    await expectProblem(await render('camera.width=abc'), 422, { type: 'wrong-type', field: 'camera.width' });
    await expectProblem(await postJson(d.url + '/v1/render', { camera: 5 }), 422, { field: 'camera' });
  });

  test('out of range: 422 with minimum, maximum and exclusiveness', async () => {
    const body = await expectProblem(await render('camera.fov=0'), 422, { type: 'out-of-range', field: 'camera.fov' });
    assert.equal(body.minimum, 0);
    assert.equal(body.maximum, 179.9);
    assert.equal(body.exclusive_minimum, true);
    const e = await expectProblem(await postJson(d.url + '/v1/render', { sky: { kind: 'plaid' } }), 422,
      { field: 'sky.kind' });
    assert.deepEqual(e.allowed_values, ['stars', 'bsc', 'four-color', 'grid', 'image', 'uniform']);
    await expectProblem(await render('integrator.method=euler'), 422, { field: 'integrator.method' });
  });

  test('a rule tying fields together: 422 naming the field', async () => {
    await expectProblem(await render('observer.r=0.5'), 422, { field: 'observer.r' });
  });

  test('allowed describes the rule broken: the pixel area, not the width\'s range', async () => {
    const body = await expectProblem(await postJson(d.url + '/v1/render', { camera: { width: 16384, height: 16384 } }),
      422, { field: 'camera.width' });
    assert.match(body.allowed, /camera\.width x camera\.height .*16777216/);
    assert.equal(body.maximum, undefined);
    const crop = await expectProblem(await render('camera.width=640&camera.height=360&crop.x=600&crop.width=100&crop.height=10'),
      422, { field: 'crop.width' });
    assert.match(crop.allowed, /crop\.x \+ crop\.width .*640/);
  });

  test('allowed for sky.image: the name of a stored sky, whether missing, unknown or malformed', async () => {
    for (const q of ['sky.kind=image', 'sky.kind=image&sky.image=nope', 'sky.kind=image&sky.image=a..b']) {
      const body = await expectProblem(await render(fastQuery('&' + q)), 422, { field: 'sky.image' });
      assert.match(body.allowed, /stored sky.*GET \/v1\/skies/, q);
      assert.equal(body.max_length, undefined, q);
    }
  });

  test('NaN and infinite numbers in JSON: 400', async () => {
    for (const text of ['{"camera":{"fov":NaN}}', '{"camera":{"fov":Infinity}}', '{"camera":{"fov":1e999}}'])
      await expectProblem(await postJson(d.url + '/v1/render', text), 400, { type: 'malformed-json' });
    await expectProblem(await render('camera.fov=nan'), 422, { field: 'camera.fov' });
  });

  test('malformed JSON: 400 with the byte offset', async () => {
    const body = await expectProblem(await postJson(d.url + '/v1/render', '{"camera": {"fov": 30,}}'), 400,
      { type: 'malformed-json' });
    assert.match(body.detail, /byte offset \d+/);
    await expectProblem(await postJson(d.url + '/v1/render', ''), 400, { type: 'malformed-json' });
  });

  test('duplicate keys: 400', async () => {
    const body = await expectProblem(await postJson(d.url + '/v1/render', '{"rg": 1, "rg": 2}'), 400,
      { type: 'malformed-json' });
    assert.match(body.detail, /duplicate/);
  });

  test('a query parameter without a value: 400', async () => {
    await expectProblem(await render('camera.fov'), 400, { type: 'malformed-query', field: 'camera.fov' });
  });
});

describe('request errors and limits', () => {
  test('a body over --max-body: 413 naming the limit', async () => {
    const big = JSON.stringify({ sky: { image: 'x'.repeat(50) }, pad: ' '.repeat(3000) });
    const body = await expectProblem(await postJson(d.url + '/v1/render', big), 413, { type: 'body-too-large' });
    assert.equal(body.limit.name, 'max-body');
    assert.equal(body.limit.value, 2048);
  });

  test('a chunked body over --max-body: 413', async () => {
    const stream = new ReadableStream({
      start(c) { for (let i = 0; i < 10; i++) c.enqueue(new TextEncoder().encode(' '.repeat(500))); c.close(); },
    });
    const res = await fetch(d.url + '/v1/render', { method: 'POST', headers: { 'Content-Type': 'application/json' },
      body: stream, duplex: 'half' });
    await expectProblem(res, 413);
  });

  test('a wrong content type: 415 saying what is accepted', async () => {
    for (const ct of ['text/plain', 'application/x-www-form-urlencoded', 'application/jsonx']) {
      const res = await fetch(d.url + '/v1/render', { method: 'POST', headers: { 'Content-Type': ct }, body: '{}' });
      assert.equal(res.headers.get('accept-post'), 'application/json');
      const body = await expectProblem(res, 415, { type: 'unsupported-media-type' });
      assert.equal(body.accept, 'application/json');
    }
  });

  test('too many pixels: 422 naming --max-pixels', async () => {
    const body = await expectProblem(await render('camera.width=1000&camera.height=1000&integrator.method=exact'), 422,
      { type: 'limit-exceeded', field: 'camera.width' });
    assert.equal(body.limit.name, 'max-pixels');
    assert.equal(body.limit.value, 100000);
    assert.match(body.detail, /max-pixels/);
  });

  test('too many samples or steps: 422 naming the limit', async () => {
    let body = await expectProblem(await render(fastQuery('&camera.samples=4')), 422, { field: 'camera.samples' });
    assert.equal(body.limit.name, 'max-samples');
    body = await expectProblem(await render(fastQuery('&integrator.max_steps=2000000')), 422,
      { field: 'integrator.max_steps' });
    assert.equal(body.limit.name, 'max-steps');
  });

  test('too large a cost: 422 naming --max-cost', async () => {
    const body = await expectProblem(
      await render('camera.width=300&camera.height=300&camera.samples=3&integrator.method=rk4&integrator.step=fixed&integrator.tau=0.01&mode=direct'),
      422, { type: 'limit-exceeded' });
    assert.equal(body.limit.name, 'max-cost');
    assert.match(body.detail, /max-cost/);
  });

  test('the cost follows the hybrid step: tau = 0.0001 rg is 400 times the default cost per ray', async () => {
    const hasMode = await sceneHasMode(d.url);
    const body = await expectProblem(
      await render(`integrator.tau=0.0001&camera.width=200&camera.height=100${hasMode ? '&mode=direct' : ''}`), 422,
      { type: 'limit-exceeded' });
    assert.equal(body.limit.name, 'max-cost');
    const steps = Number(/x (\d+) steps each/.exec(body.detail)[1]);
    assert.ok(steps >= 229978 / 2 && steps <= 3 * 229978, `${steps} steps per ray`); /* symray trace: 229978 */
  });

  test('mode table: building the table at a tiny step is over --max-cost too', async () => {
    if (!(await sceneHasMode(d.url))) return;
    const body = await expectProblem(await render('integrator.tau=0.0001&camera.width=64&camera.height=36'), 422,
      { type: 'limit-exceeded' });
    assert.equal(body.limit.name, 'max-cost');
  });
});
