// load.test.mjs — admission and lifetime: more renders than slots (503 +
// Retry-After, never a crash), the queue, the per-client cap (429), the
// render deadline (504), a client that hangs up (its render is cancelled and
// its slot freed), /healthz staying fast, and SIGTERM with a render in flight.
import assert from 'node:assert/strict';
import net from 'node:net';
import { describe, test } from 'node:test';

import { expectProblem, fastQuery, getJson, metric, pngSize, sceneHasMode, slowQuery, startDaemon, waitFor } from './helpers.mjs';

async function withDaemon(args, body) {
  const d = await startDaemon(args);
  try {
    await body(d, await sceneHasMode(d.url));
  } finally {
    assert.equal((await d.stop()).code, 0, d.stderr());
  }
}

describe('admission', () => {
  test('more concurrent renders than slots: one renders, the rest get 503 + Retry-After', async () => {
    await withDaemon(['--slots', '1', '--threads', '1', '--queue-depth', '0'], async (d, hasMode) => {
      const renders = [0, 1, 2, 3, 4].map(k => fetch(`${d.url}/v1/render.png?${slowQuery(hasMode, 96, 54, `&camera.fov=${30 + k}`)}`));
      await waitFor('a render in progress', async () => (await metric(d.url, 'symray_renders_in_progress')) === 1, 5000, 10);
      // cheap routes stay fast while the slot is busy
      const t0 = performance.now();
      const { body } = await getJson(d.url + '/healthz');
      assert.ok(performance.now() - t0 < 250, `healthz took ${performance.now() - t0} ms`);
      assert.equal(body.renders_in_progress, 1);
      const results = await Promise.all(renders);
      const ok = results.filter(r => r.status === 200), busy = results.filter(r => r.status === 503);
      assert.equal(ok.length, 1, results.map(r => r.status).join(' '));
      assert.equal(busy.length, 4);
      for (const r of busy) {
        assert.ok(Number(r.headers.get('retry-after')) >= 1);
        await expectProblem(r, 503, { type: 'busy' });
      }
      assert.deepEqual(pngSize(Buffer.from(await ok[0].arrayBuffer())), { width: 96, height: 54 });
      assert.equal(await metric(d.url, 'symray_rejections_total{reason="busy"}'), 4);
      assert.equal((await getJson(d.url + '/healthz')).body.status, 'ok');
    });
  });

  test('renders wait in the bounded queue for a slot', async () => {
    await withDaemon(['--slots', '1', '--threads', '1', '--queue-depth', '2', '--queue-wait', '30'], async (d, hasMode) => {
      const results = await Promise.all([0, 1, 2].map(k => fetch(`${d.url}/v1/render.png?${slowQuery(hasMode, 48, 27, `&camera.fov=${40 + k}`)}`)));
      assert.deepEqual(results.map(r => r.status), [200, 200, 200]);
      for (const r of results) await r.arrayBuffer();
    });
  });

  test('one client over --renders-per-client: 429 + Retry-After', async () => {
    await withDaemon(['--slots', '2', '--threads', '1', '--renders-per-client', '1'], async (d, hasMode) => {
      const results = await Promise.all([0, 1].map(k => fetch(`${d.url}/v1/render.png?${slowQuery(hasMode, 64, 36, `&camera.fov=${50 + k}`)}`)));
      const statuses = results.map(r => r.status).sort();
      assert.deepEqual(statuses, [200, 429]);
      const limited = results.find(r => r.status === 429);
      assert.ok(Number(limited.headers.get('retry-after')) >= 1);
      const body = await expectProblem(limited, 429, { type: 'too-many-requests' });
      assert.equal(body.limit.name, 'renders-per-client');
      await results.find(r => r.status === 200).arrayBuffer();
    });
  });

  test('a render past --deadline is cancelled: 504 naming the limit, and the slot is free again', async () => {
    await withDaemon(['--slots', '1', '--threads', '1', '--deadline', '0.2'], async (d, hasMode) => {
      const t0 = Date.now();
      const res = await fetch(`${d.url}/v1/render.png?${slowQuery(hasMode, 320, 180)}`);
      const body = await expectProblem(res, 504, { type: 'deadline' });
      assert.equal(body.title, 'The render took longer than the deadline');
      assert.equal(body.limit.name, 'deadline');
      assert.ok(Date.now() - t0 < 5000);
      assert.equal(await metric(d.url, 'symray_rejections_total{reason="deadline"}'), 1);
      const next = await fetch(`${d.url}/v1/render.png?${fastQuery()}`);
      assert.equal(next.status, 200);
      await next.arrayBuffer();
    });
  });

  test('a client that hangs up mid-render: the render is cancelled and its slot freed', async () => {
    await withDaemon(['--slots', '1', '--threads', '1'], async (d, hasMode) => {
      const ctl = new AbortController();
      const slow = fetch(`${d.url}/v1/render.png?${slowQuery(hasMode, 320, 180)}`, { signal: ctl.signal }).catch(e => e);
      await waitFor('the render to start', async () => (await metric(d.url, 'symray_renders_in_progress')) === 1, 5000, 10);
      const t0 = Date.now();
      ctl.abort();
      assert.equal((await slow).name, 'AbortError');
      await waitFor('the slot to be freed', async () => (await metric(d.url, 'symray_renders_in_progress')) === 0, 3000, 20);
      assert.ok(Date.now() - t0 < 3000);
      assert.equal(await metric(d.url, 'symray_rejections_total{reason="client_gone"}'), 1);
      const next = await fetch(`${d.url}/v1/render.png?${fastQuery()}`);
      assert.equal(next.status, 200);
      await next.arrayBuffer();
    });
  });
});

describe('shutdown', () => {
  test('SIGTERM with a render in flight: the render completes, new connections are refused, exit 0', async () => {
    const d = await startDaemon(['--slots', '1', '--threads', '1']);
    const hasMode = await sceneHasMode(d.url);
    const inflight = fetch(`${d.url}/v1/render.png?${slowQuery(hasMode, 80, 45)}`);
    await waitFor('the render to start', async () => (await metric(d.url, 'symray_renders_in_progress')) === 1, 5000, 10);
    d.child.kill('SIGTERM');
    await waitFor('draining', async () => /shutting down/.test(d.stderr()), 3000, 10);
    const { hostname, port } = new URL(d.url);
    const refused = await new Promise(done => {
      const sock = net.connect(Number(port), hostname);
      sock.on('connect', () => { sock.destroy(); done('connected'); });
      sock.on('error', e => done(e.code));
    });
    assert.equal(refused, 'ECONNREFUSED');
    const res = await inflight;
    assert.equal(res.status, 200);
    assert.deepEqual(pngSize(Buffer.from(await res.arrayBuffer())), { width: 80, height: 45 });
    const { code } = await d.stop();
    assert.equal(code, 0);
    assert.match(d.stderr(), /symray: stopped/);
  });

  test('SIGINT on an idle daemon exits 0 at once', async () => {
    const d = await startDaemon([]);
    const t0 = Date.now();
    const { code } = await d.stop('SIGINT');
    assert.equal(code, 0);
    assert.ok(Date.now() - t0 < 2000);
  });
});
