// trace_bounds.test.mjs — issue 12, item 5: a trace's output and memory are
// bounded before it runs (states x methods by --max-trace-states, its reply's
// worst-case bytes by --max-trace-bytes, replies not yet taken by their
// clients by --reply-bytes), and a running trace obeys --deadline and its
// client's hang-up inside a single ray, as renders do.
import assert from 'node:assert/strict';
import net from 'node:net';
import { describe, test } from 'node:test';

import { expectProblem, metric, postJson, startDaemon, waitFor } from './helpers.mjs';

// The io layer's bound (symray_io.h): a fixed part per result and a part per
// state, plus {"results":[ ]} and the commas. Written out here so that a
// reply longer than the bound fails the test.
const FIXED_MAX = 4096;
const STATE_MAX = 240;
const bound = (methods, states) => 14 + methods * (FIXED_MAX + states * STATE_MAX + 1);

// A ray of many steps, traced (not looked up in a table): about 1e6 steps of gl4 in the global frame.
const SLOW = { mode: 'direct', pixel: [320, 180], integrator: { method: 'gl4', frame: 'global', tau: 1e-6 } };

async function withDaemon(args, fn) {
  const d = await startDaemon(args);
  try {
    await fn(d);
  } finally {
    assert.equal((await d.stop()).code, 0);
  }
}

describe('a trace\'s output is bounded before it runs', () => {
  test('states x methods past --max-trace-states: 422 naming the limit, however the product is made', async () => {
    await withDaemon(['--max-trace-states', '100'], async d => {
      const trace = body => postJson(d.url + '/v1/trace', body);
      const ok = await trace({ mode: 'direct', pixel: [10, 10], states: 50, methods: ['rk4', 's2'] });
      assert.equal(ok.status, 200);
      const { results } = await ok.json();
      assert.deepEqual(results.map(r => r.states.length), [50, 50]);
      for (const states of [-1, 1.5, '3', null]) // not a count: the member's rule, not the server's limit
        await expectProblem(await trace({ pixel: [10, 10], states }), 422, { type: 'wrong-type', field: 'states' });
      for (const [states, methods] of [[51, ['rk4', 's2']], [101, ['rk4']], [4, Array(26).fill('rk4')]]) {
        const body = await expectProblem(await trace({ pixel: [10, 10], states, methods }), 422,
          { type: 'limit-exceeded', field: 'states' });
        assert.equal(body.limit.name, 'max-trace-states');
        assert.equal(body.limit.value, 100);
      }
    });
  });

  test('a reply that could pass --max-trace-bytes: 422 naming the limit; an admitted reply stays within its bound', async () => {
    await withDaemon(['--max-trace-states', '100000', '--max-trace-bytes', '200000'], async d => {
      const trace = body => postJson(d.url + '/v1/trace', body);
      // 32 results without states: 32 x 4097 + 14 bytes at most, under 200000
      const many = await trace({ pixel: [10, 10], mode: 'direct', methods: Array(32).fill('rk4') });
      assert.equal(many.status, 200);
      assert.ok((await many.text()).length <= bound(32, 0));
      // 600 states on 1 method: 4096 + 600 x 240 + 15 = 148111 bytes at most
      const one = await trace({ pixel: [10, 10], mode: 'direct', states: 600, integrator: { tau: 0.001 } });
      assert.equal(one.status, 200);
      const text = await one.text();
      assert.equal(JSON.parse(text).results[0].states.length, 600);
      assert.ok(text.length <= bound(1, 600), `${text.length} > ${bound(1, 600)}`);
      // the same on 2 methods could take 296208 bytes
      const body = await expectProblem(await trace({ pixel: [10, 10], states: 600, methods: ['rk4', 's2'] }), 422,
        { type: 'limit-exceeded', field: 'states' });
      assert.equal(body.limit.name, 'max-trace-bytes');
      assert.equal(body.limit.value, 200000);
    });
  });

  test('replies not taken by their clients hold --reply-bytes: past it another trace gets 503, once read it is 200', async () => {
    // one reply of 100000 states (~19 MB, more than loopback's socket buffers take) bound at 24.0 MB
    const args = ['--max-trace-states', '100000', '--max-trace-bytes', '33554432', '--reply-bytes', '30000000'];
    await withDaemon(args, async d => {
      const big = JSON.stringify({ mode: 'direct', pixel: [10, 10], states: 100000, integrator: { method: 'rk4', tau: 0.0001 } });
      const { port } = new URL(d.url);
      const sock = net.connect(Number(port), '127.0.0.1');
      sock.pause(); // never read: the reply waits in the daemon
      let got = 0;
      sock.on('data', b => { got += b.length; });
      await new Promise(r => sock.on('connect', r));
      sock.write(`POST /v1/trace HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: ${big.length}\r\n\r\n${big}`);
      await waitFor('the first trace to finish', async () => (await metric(d.url, 'symray_rays_total{kind="trace"}')) === 1 &&
        (await metric(d.url, 'symray_renders_in_progress')) === 0, 20000, 50);
      const second = await postJson(d.url + '/v1/trace', JSON.parse(big));
      const body = await expectProblem(second, 503, { type: 'busy' });
      assert.match(body.detail, /--reply-bytes/);
      assert.ok(second.headers.get('retry-after'));
      // a small trace still fits beside it
      assert.equal((await postJson(d.url + '/v1/trace', { pixel: [10, 10] })).status, 200);
      const ended = new Promise(r => sock.on('end', r));
      sock.resume();
      await ended;
      assert.ok(got > 15e6, `read ${got} bytes`);
      await waitFor('the budget given back', async () => (await postJson(d.url + '/v1/trace', { pixel: [1, 1] })).status === 200);
      const again = await postJson(d.url + '/v1/trace', JSON.parse(big));
      assert.equal(again.status, 200);
      await again.arrayBuffer();
    });
  });
});

// Sends a trace on a raw connection that is never read; resolves the socket once the trace has run.
async function unreadTrace(d, body, localAddress) {
  const { port } = new URL(d.url);
  const before = await metric(d.url, 'symray_rays_total{kind="trace"}');
  const sock = net.connect({ port: Number(port), host: '127.0.0.1', localAddress });
  sock.pause();
  await new Promise(r => sock.on('connect', r));
  const text = JSON.stringify(body);
  sock.write(`POST /v1/trace HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: ${text.length}\r\n\r\n${text}`);
  await waitFor('the trace to run', async () => (await metric(d.url, 'symray_rays_total{kind="trace"}')) > before &&
    (await metric(d.url, 'symray_renders_in_progress')) === 0, 20000, 50);
  return sock;
}

describe('one client\'s unread replies', () => {
  test('count against --renders-per-client: its next trace gets 429, another client\'s 200', async () => {
    const args = ['--max-trace-states', '100000', '--max-trace-bytes', '33554432', '--reply-bytes', '200000000',
      '--renders-per-client', '2'];
    await withDaemon(args, async d => {
      const big = { mode: 'direct', pixel: [10, 10], states: 100000, integrator: { method: 'rk4', tau: 0.0001 } };
      const held = [await unreadTrace(d, big), await unreadTrace(d, big)];
      const third = await postJson(d.url + '/v1/trace', { pixel: [1, 1] });
      const body = await expectProblem(third, 429, { type: 'too-many-requests' });
      assert.equal(body.limit.name, 'renders-per-client');
      const other = await unreadTrace(d, { pixel: [1, 1] }, '127.0.0.2');
      other.resume();
      other.destroy();
      for (const s of held) s.destroy(); // hung up: their replies are dropped and the places given back
      await waitFor('the places given back', async () => (await postJson(d.url + '/v1/trace', { pixel: [1, 1] })).status === 200);
    });
  });
});

describe('a running trace is cancelled inside its ray', () => {
  test('past --deadline: 504 naming the limit soon after it, and the slot is free again', async () => {
    // admission would refuse this trace up front at the real cost per step: pin it tiny so it runs
    await withDaemon(['--deadline', '0.3', '--seconds-per-step', '1e-12', '--slots', '1'], async d => {
      const t0 = Date.now();
      const res = await postJson(d.url + '/v1/trace', { ...SLOW, methods: Array(8).fill('gl4') });
      const body = await expectProblem(res, 504, { type: 'deadline' });
      assert.equal(body.limit.name, 'deadline');
      assert.match(body.detail, /trace/);
      assert.ok(Date.now() - t0 < 1500, `answered after ${Date.now() - t0} ms`);
      assert.equal(await metric(d.url, 'symray_renders_in_progress'), 0);
      assert.equal((await postJson(d.url + '/v1/trace', { pixel: [1, 1] })).status, 200);
    });
  });

  test('when its client hangs up: the slot is freed within a second', async () => {
    await withDaemon(['--deadline', '60', '--seconds-per-step', '1e-12', '--slots', '1'], async d => {
      const { port } = new URL(d.url);
      const body = JSON.stringify({ ...SLOW, methods: Array(8).fill('gl4') });
      const sock = net.connect(Number(port), '127.0.0.1');
      await new Promise(r => sock.on('connect', r));
      sock.write(`POST /v1/trace HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: ${body.length}\r\n\r\n${body}`);
      await waitFor('the trace to hold the slot', async () => (await metric(d.url, 'symray_renders_in_progress')) === 1, 5000, 10);
      await new Promise(r => setTimeout(r, 200));
      const t0 = Date.now();
      sock.destroy();
      await waitFor('the slot to be freed', async () => (await metric(d.url, 'symray_renders_in_progress')) === 0, 3000, 20);
      assert.ok(Date.now() - t0 < 1000, `freed after ${Date.now() - t0} ms`);
      await waitFor('the hang-up counted', async () => (await metric(d.url, 'symray_rejections_total{reason="client_gone"}')) >= 1);
    });
  });
});
