// endpoints.test.mjs — the small endpoints, routing, CORS, static files,
// /openapi.json and /metrics, against a live daemon.
import assert from 'node:assert/strict';
import { mkdirSync, rmSync, symlinkSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';

import { ADMIN, expectProblem, fastQuery, getJson, rawRequest, startDaemon, tempDir } from './helpers.mjs';

let d, web;

before(async () => {
  web = tempDir('symray-web-');
  writeFileSync(path.join(web, 'index.html'), '<!doctype html><title>symray</title>');
  writeFileSync(path.join(web, 'app.js'), 'console.log(1);');
  writeFileSync(path.join(web, 'style.css'), 'body{}');
  writeFileSync(path.join(web, '.secret'), 'no');
  mkdirSync(path.join(web, 'img'));
  writeFileSync(path.join(web, 'img', 'a.png'), 'x');
  symlinkSync('/etc/passwd', path.join(web, 'passwd.txt'));
  d = await startDaemon(['--web-dir', web]);
});
after(async () => {
  assert.equal((await d.stop()).code, 0);
  rmSync(web, { recursive: true, force: true });
});

describe('service endpoints', () => {
  test('GET /healthz is ok and not cached', async () => {
    const { res, body } = await getJson(d.url + '/healthz');
    assert.equal(body.status, 'ok');
    assert.equal(typeof body.renders_in_progress, 'number');
    assert.equal(res.headers.get('cache-control'), 'no-store');
    assert.match(res.headers.get('content-type'), /^application\/json/);
  });

  test('GET /readyz is ready', async () => {
    const { body } = await getJson(d.url + '/readyz');
    assert.equal(body.status, 'ready');
  });

  test('GET /v1/version names the engine and libraries', async () => {
    const { body } = await getJson(d.url + '/v1/version');
    assert.equal(body.name, 'symray');
    assert.match(body.version, /^\d+\.\d+\.\d+/);
    assert.equal(body.libmicrohttpd, '0.9.75');
    assert.ok(body.slots >= 1 && body.threads_per_render >= 1 && body.cpus >= 1);
  });

  test('GET /v1/integrators lists the registry with one default', async () => {
    const { body } = await getJson(d.url + '/v1/integrators');
    const names = body.integrators.map(m => m.name);
    for (const n of ['s2', 's4', 'rk4', 'gl4', 'dopri5', 'exact']) assert.ok(names.includes(n), n);
    assert.equal(body.integrators.filter(m => m.default).length, 1);
    assert.equal(body.default.method, body.integrators.find(m => m.default).name);
    const rk4 = body.integrators.find(m => m.name === 'rk4');
    assert.equal(rk4.order, 4);
    assert.equal(rk4.symplectic, false);
    assert.deepEqual(rk4.frames, ['planar', 'global']);
    // each method's own default step, in rg; the default's is the step a scene without tau gets
    assert.ok(body.integrators.every(m => m.tau_rg > 0), 'every method has its step');
    const def = body.integrators.find(m => m.default);
    assert.equal(def.tau_rg * 1, body.default.tau);
    assert.equal(rk4.tau_rg, 0.04);
    // and the scene's rule for tau says where that step is read (the page applies it from there)
    const { body: doc } = await getJson(d.url + '/openapi.json');
    const rule = doc.components.schemas.Scene.properties.integrator.properties.tau['x-symray-follows'];
    assert.deepEqual(rule.per_unit_from, { field: 'integrator.method', key: 'tau_rg' });
    assert.equal(rule.per_unit, def[rule.per_unit_from.key]);
  });

  test('GET /v1/skies lists the built-in kinds and no stored sky yet', async () => {
    const { body } = await getJson(d.url + '/v1/skies');
    assert.equal(body.storage, true);
    assert.deepEqual(body.builtin, ['stars', 'bsc', 'four-color', 'grid', 'uniform']);
    assert.deepEqual(body.stored, []);
  });
});

describe('routing', () => {
  test('an unknown route under /v1 is a 404 problem', async () => {
    await expectProblem(await fetch(d.url + '/v1/nope'), 404, { type: 'not-found' });
  });

  test('a wrong method is a 405 problem with Allow', async () => {
    const res = await fetch(d.url + '/v1/render', { method: 'GET' });
    assert.equal(res.headers.get('allow'), 'POST, OPTIONS');
    await expectProblem(res, 405, { type: 'method-not-allowed' });
    const res2 = await fetch(d.url + '/v1/jobs/abc', { method: 'PUT' });
    assert.equal(res2.headers.get('allow'), 'GET, HEAD, DELETE, OPTIONS');
    await expectProblem(res2, 405);
  });

  test('HEAD answers like GET without a body', async () => {
    const res = await fetch(d.url + '/v1/render.png?' + fastQuery(), { method: 'HEAD' });
    assert.equal(res.status, 200);
    assert.equal(res.headers.get('content-type'), 'image/png');
    assert.ok(res.headers.get('etag'));
    assert.equal((await res.arrayBuffer()).byteLength, 0);
  });

  test('a request line too long for the connection memory is refused, not crashed on', async () => {
    const reply = await rawRequest(d.url, `GET /v1/render.png?camera.fov=${'9'.repeat(200000)} HTTP/1.1\r\nHost: x\r\n\r\n`);
    assert.match(reply, /^HTTP\/1\.1 (414|431|400)/);
    const { body } = await getJson(d.url + '/healthz');
    assert.equal(body.status, 'ok');
  });
});

describe('CORS', () => {
  test('GET responses allow any origin and expose the caching headers', async () => {
    const res = await fetch(d.url + '/v1/render.png?' + fastQuery(), { headers: { Origin: 'https://example.org' } });
    assert.equal(res.status, 200);
    assert.equal(res.headers.get('access-control-allow-origin'), '*');
    const exposed = res.headers.get('access-control-expose-headers');
    for (const h of ['ETag', 'Content-Location', 'Server-Timing', 'Retry-After']) assert.ok(exposed.includes(h), h);
    await res.arrayBuffer();
  });

  test('OPTIONS preflight is 204 with methods, headers and max-age; POST is not offered to other origins', async () => {
    const res = await fetch(d.url + '/v1/estimate', {
      method: 'OPTIONS',
      headers: { Origin: 'https://example.org', 'Access-Control-Request-Method': 'POST',
        'Access-Control-Request-Headers': 'content-type' },
    });
    assert.equal(res.status, 204);
    assert.equal(res.headers.get('access-control-allow-origin'), '*');
    assert.doesNotMatch(res.headers.get('access-control-allow-methods'), /POST/);
    assert.match(res.headers.get('access-control-allow-methods'), /GET/);
    assert.match(res.headers.get('access-control-allow-headers'), /Content-Type/);
    assert.equal(res.headers.get('access-control-max-age'), '86400');
  });

  test('other origins are not offered PUT or DELETE on skies', async () => {
    const res = await fetch(d.url + '/v1/skies/milkyway', { method: 'OPTIONS' });
    assert.equal(res.status, 204);
    const methods = res.headers.get('access-control-allow-methods');
    assert.ok(methods.includes('GET') && !methods.includes('PUT') && !methods.includes('DELETE'), methods);
  });

  test('an error carries the CORS header too', async () => {
    const res = await fetch(d.url + '/v1/render.png?camera.fov=500');
    assert.equal(res.headers.get('access-control-allow-origin'), '*');
    await expectProblem(res, 422);
  });
});

describe('static files', () => {
  test('GET / is index.html', async () => {
    const res = await fetch(d.url + '/');
    assert.equal(res.status, 200);
    assert.equal(res.headers.get('content-type'), 'text/html; charset=utf-8');
    assert.match(await res.text(), /<title>symray/);
  });

  test('files get their content types', async () => {
    for (const [file, type] of [['/app.js', 'text/javascript; charset=utf-8'], ['/style.css', 'text/css; charset=utf-8'],
      ['/img/a.png', 'image/png']]) {
      const res = await fetch(d.url + file);
      assert.equal(res.status, 200, file);
      assert.equal(res.headers.get('content-type'), type, file);
      await res.arrayBuffer();
    }
  });

  test('traversal, dot files, symlinks out and missing files are 404', async () => {
    for (const p of ['/../etc/passwd', '/%2e%2e/%2e%2e/etc/passwd', '/img/../../x', '/.secret', '/passwd.txt',
      '/img/', '/nope.js', '/a//b', '/img%2f..%2f..%2fetc%2fpasswd']) {
      const reply = await rawRequest(d.url, `GET ${p} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n`);
      assert.match(reply, /^HTTP\/1\.1 (404|400)/, `${p}: ${reply.slice(0, 80)}`);
      assert.ok(!reply.includes('root:'), p);
    }
  });

  test('no --web-dir: / is a clean 404', async () => {
    const d2 = await startDaemon(['--web-dir', '']);
    try {
      await expectProblem(await fetch(d2.url + '/'), 404, { type: 'not-found' });
    } finally {
      assert.equal((await d2.stop()).code, 0);
    }
  });
});

describe('GET /openapi.json', () => {
  test('is OpenAPI 3.1 with every route', async () => {
    const { body } = await getJson(d.url + '/openapi.json');
    assert.equal(body.openapi, '3.1.0');
    const expected = {
      '/healthz': ['get'], '/metrics': ['get'], '/openapi.json': ['get'], '/v1/version': ['get'],
      '/v1/integrators': ['get'], '/v1/render.png': ['get'], '/v1/render': ['post'], '/v1/trace': ['post'],
      '/v1/jobs': ['post'], '/v1/jobs/{id}': ['get', 'delete'], '/v1/jobs/{id}/image.png': ['get'],
      '/v1/skies': ['get'], '/v1/skies/{name}': ['get', 'put', 'delete'], '/': ['get'],
    };
    for (const [p, methods] of Object.entries(expected))
      for (const m of methods) assert.ok(body.paths[p] && body.paths[p][m], `${m} ${p}`);
  });

  test('every problem a reply carries is one of /openapi.json\'s types, with that type\'s status and title', async () => {
    const { body } = await getJson(d.url + '/openapi.json');
    const types = body.components['x-problem-types'];
    assert.deepEqual(body.components.schemas.Problem.properties.type.enum, types.map(t => t.type));
    assert.ok(types.length >= 30, `${types.length} types`);
    const json = { 'Content-Type': 'application/json' };
    const replies = await Promise.all([
      fetch(d.url + '/v1/nothing'),
      fetch(d.url + '/v1/render', { method: 'DELETE' }),
      fetch(d.url + '/v1/render', { method: 'POST', headers: json, body: '{"camera": ' }),
      fetch(d.url + '/v1/render', { method: 'POST', headers: json, body: '{"bogus": 1}' }),
      fetch(d.url + '/v1/render', { method: 'POST', headers: { 'Content-Type': 'text/plain' }, body: '{}' }),
      fetch(d.url + '/v1/render', { method: 'POST', headers: json, body: ' '.repeat(70000) }),
      fetch(d.url + '/v1/render.png?camera.width=99999&camera.height=99999'),
      fetch(d.url + '/v1/render.png?camera.fov=500'),
      fetch(d.url + '/v1/skies/x', { method: 'PUT', headers: { 'Content-Type': 'image/png' }, body: 'x' }),
      fetch(d.url + '/v1/jobs/nope'),
      fetch(d.url + '/v1/trace', { method: 'POST', headers: json, body: '{"pixel": [1, 1], "states": 99999999}' }),
    ]);
    const seen = new Set();
    for (const res of replies) {
      const p = await res.json();
      const t = types.find(x => x.type === p.type);
      assert.ok(t, `${p.type} is not in x-problem-types`);
      assert.equal(res.status, t.status, p.type);
      assert.equal(p.title, t.title, p.type);
      seen.add(p.type);
    }
    assert.ok(seen.size >= 8, [...seen].join());
  });

  test('every answer a client must handle is documented: 200 replace, 304, and the 504 deadline type', async () => {
    const { body } = await getJson(d.url + '/openapi.json');
    const put = body.paths['/v1/skies/{name}'].put.responses;
    assert.ok(put['201'] && put['200'], Object.keys(put).join());
    for (const route of ['/v1/render.png', '/v1/skies/{name}', '/v1/jobs/{id}/image.png'])
      assert.ok(body.paths[route].get.responses['304'], route);
    const late = body.paths['/v1/render.png'].get.responses['504'];
    assert.match(late.description, /urn:symray:problem:deadline/);
    assert.ok(body.paths['/v1/render'].post.responses['504']);
    assert.match(body.components.schemas.Problem.properties.type.description, /deadline/);
  });

  test('the query parameters of /v1/render.png are the parameter table, with ranges and defaults', async () => {
    const { body } = await getJson(d.url + '/openapi.json');
    const params = Object.fromEntries(body.paths['/v1/render.png'].get.parameters.map(p => [p.name, p]));
    for (const n of ['rg', 'observer.r', 'camera.fov', 'camera.width', 'camera.forward', 'sky.kind', 'sky.radius',
      'integrator.method', 'integrator.max_steps'])
      assert.ok(params[n], n);
    assert.deepEqual(params['camera.fov'].schema.exclusiveMinimum, 0);
    assert.equal(params['camera.fov'].schema.maximum, 179.9);
    assert.equal(params['camera.fov'].schema.default, '60');
    assert.equal(params['camera.width'].schema.type, 'integer');
    assert.ok(params['sky.kind'].schema.enum.includes('four-color'));
    assert.ok(params['integrator.method'].schema.enum.includes('exact'));
    assert.equal(params['camera.forward'].explode, false);
    const scene = body.components.schemas.Scene;
    assert.equal(scene.properties.camera.properties.fov.maximum, 179.9);
    assert.equal(scene.properties.camera.properties.fov.default, 60);
    assert.equal(scene.additionalProperties, false);
  });

  test('x-symray-limits lists every limit with bounds, default and value', async () => {
    const { body } = await getJson(d.url + '/openapi.json');
    const limits = Object.fromEntries(body['x-symray-limits'].map(l => [l.name, l]));
    for (const n of ['max-body', 'max-pixels', 'max-samples', 'max-steps', 'max-cost', 'deadline',
      'renders-per-client', 'slots', 'queue-depth', 'cache-bytes', 'max-age', 'sky-max-bytes']) {
      assert.ok(limits[n], n);
      assert.equal(typeof limits[n].help, 'string');
    }
    assert.equal(limits['max-pixels'].default, 4194304);
    assert.equal(limits['max-pixels'].value, 4194304);
    assert.equal(limits.deadline.unit, 's');
  });
});

describe('GET /metrics', () => {
  test('needs a credential: 401 with WWW-Authenticate without one or with a wrong one', async () => {
    const none = await expectProblem(await fetch(d.url + '/metrics'), 401, { type: 'unauthorized' });
    assert.equal(none.field, 'Authorization');
    const wrong = await fetch(d.url + '/metrics', { headers: { Authorization: 'Bearer not-the-token-0123456789' } });
    assert.match(wrong.headers.get('www-authenticate'), /^Bearer realm="symray", error="invalid_token"/);
    await expectProblem(wrong, 401, { type: 'unauthorized' });
  });

  test('is Prometheus text with requests by route and status', async () => {
    await (await fetch(d.url + '/healthz')).text();
    await (await fetch(d.url + '/v1/nope')).text();
    const res = await fetch(d.url + '/metrics', { headers: ADMIN });
    assert.equal(res.status, 200);
    assert.match(res.headers.get('content-type'), /^text\/plain; version=0\.0\.4/);
    const text = await res.text();
    assert.ok(text.endsWith('\n'));
    assert.match(text, /^symray_http_requests_total\{route="\/healthz",method="GET",code="200"\} [1-9]/m);
    assert.match(text, /^symray_http_requests_total\{route="none",method="GET",code="404"\} [1-9]/m);
    for (const name of ['# TYPE symray_render_duration_seconds histogram', 'symray_render_duration_seconds_bucket{le="+Inf"}',
      'symray_rays_total{kind="render"}', 'symray_steps_total{kind="render"}', 'symray_cache_hits_total',
      'symray_cache_misses_total', 'symray_renders_in_progress', 'symray_rejections_total{reason="busy"}',
      'symray_rejections_total{reason="client_limit"}', 'symray_build_info'])
      assert.ok(text.includes(name), name);
  });
});
