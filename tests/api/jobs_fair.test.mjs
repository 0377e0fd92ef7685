// jobs_fair.test.mjs — jobs do not starve interactive renders (hostile round
// 1, #3): on one slot, a long job renders in pieces and yields the slot to a
// render from another client between them; jobs of two clients share the
// slot; one client's jobs are capped in number and cost; a job's image is
// the one-piece render's; other web origins get GET and HEAD, not POST.
import assert from 'node:assert/strict';
import http from 'node:http';
import { after, before, describe, test } from 'node:test';

import { expectProblem, getJson, postJson, startDaemon, waitFor } from './helpers.mjs';

// fetch cannot bind a source address: node's http can (a second client).
function from(address, url, { method = 'GET', headers = {}, body } = {}) {
  return new Promise((resolve, reject) => {
    const t0 = Date.now();
    const req = http.request(url, { method, headers, localAddress: address }, res => {
      const chunks = [];
      res.on('data', c => chunks.push(c));
      res.on('end', () => resolve({ status: res.statusCode, headers: res.headers, body: Buffer.concat(chunks), ms: Date.now() - t0 }));
    });
    req.on('error', reject);
    req.end(body);
  });
}
const json = (address, url, obj) => from(address, url, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(obj) });

// About 5 s of tracing on one thread: long enough to be many pieces.
const longJob = fov => ({ mode: 'direct', camera: { width: 160, height: 120, fov }, integrator: { tau: 0.04 } });

let d;
before(async () => {
  d = await startDaemon(['--slots', '1', '--threads', '1', '--seconds-per-step', '3e-7', '--jobs-per-client', '2',
    '--client-job-cost', '2e8']);
});
after(async () => { assert.equal((await d.stop()).code, 0); });

const job = async (address, body) => {
  const res = await json(address, `${d.url}/v1/jobs`, body);
  assert.equal(res.status, 202, res.body.toString());
  return JSON.parse(res.body);
};
const state = async j => (await getJson(d.url + j.url)).body;

describe('jobs yield the slot', () => {
  test('a render from another client answers while a long job holds the only slot', async () => {
    const small = 'v1/render.png?camera.width=48&camera.height=27&integrator.method=rk4&mode=direct&integrator.tau=0.1';
    const alone = await from('127.0.0.2', `${d.url}/${small}&camera.fov=31`);
    assert.equal(alone.status, 200);
    const j = await job('127.0.0.1', longJob(61));
    await waitFor('the job to render', async () => (await state(j)).progress > 0.05, 20000, 50);
    const during = await from('127.0.0.2', `${d.url}/${small}&camera.fov=32`);
    assert.equal(during.status, 200);
    const s = await state(j);
    assert.ok(s.state === 'running' && s.progress < 1, `the job still runs (${s.state}, ${s.progress})`);
    // a piece is about 0.05 s: the render waits at most about that, plus its own time
    assert.ok(during.ms < alone.ms + 2000, `${during.ms} ms during the job, ${alone.ms} ms alone`);
    assert.equal((await fetch(d.url + j.url, { method: 'DELETE' })).status, 204);
  });

  test('two clients\' jobs share the slot: both progress', async () => {
    const a = await job('127.0.0.3', longJob(62));
    const b = await job('127.0.0.4', longJob(63));
    await waitFor('both jobs to progress', async () => (await state(a)).progress > 0.1 && (await state(b)).progress > 0.1,
      30000, 100);
    const [sa, sb] = [await state(a), await state(b)];
    assert.ok(sa.progress < 1 && sb.progress < 1, `both still running: ${sa.progress}, ${sb.progress}`);
    for (const x of [a, b]) assert.equal((await fetch(d.url + x.url, { method: 'DELETE' })).status, 204);
  });

  test('one client\'s jobs are capped in number (429 naming the limit)', async () => {
    const js = [await job('127.0.0.5', longJob(64)), await job('127.0.0.5', longJob(65))];
    const third = await json('127.0.0.5', `${d.url}/v1/jobs`, longJob(66));
    assert.equal(third.status, 429);
    assert.equal(JSON.parse(third.body).limit.name, 'jobs-per-client');
    const other = await job('127.0.0.6', longJob(67)); /* another client is not held back */
    for (const x of [...js, other]) assert.equal((await fetch(d.url + x.url, { method: 'DELETE' })).status, 204);
  });

  test('and in cost: a client\'s unfinished jobs share one budget', async () => {
    const big = { mode: 'direct', camera: { width: 500, height: 300 }, integrator: { tau: 0.03 } }; /* about 1.2e8 ray-steps */
    const first = await job('127.0.0.7', big);
    const second = await json('127.0.0.7', `${d.url}/v1/jobs`, { ...big, camera: { ...big.camera, fov: 50 } });
    assert.equal(second.status, 429);
    assert.equal(JSON.parse(second.body).limit.name, 'client-job-cost');
    assert.equal((await fetch(d.url + first.url, { method: 'DELETE' })).status, 204);
  });

  test('a job\'s image, rendered in pieces, is the one-piece render\'s', async () => {
    const scene = { mode: 'direct', output: 'status', camera: { width: 64, height: 40, fov: 70 } };
    const j = await job('127.0.0.8', scene);
    await waitFor('the job to finish', async () => (await state(j)).state === 'done', 30000, 50);
    const piecewise = Buffer.from(await (await fetch(d.url + j.image_url)).arrayBuffer());
    const fresh = await startDaemon(['--cache-bytes', '0']);
    try {
      const whole = await postJson(`${fresh.url}/v1/render`, scene);
      assert.equal(whole.status, 200);
      assert.deepEqual(Buffer.from(await whole.arrayBuffer()), piecewise);
    } finally { assert.equal((await fresh.stop()).code, 0); }
  });
});

describe('pieces shorter than a row', () => {
  test('a job whose rows are each longer than a piece renders in runs of a row, with the one-piece render\'s bytes', async () => {
    // a seconds-per-step 30x the real one: the first pieces are the fewest pixels allowed, then they grow from what they took
    const slow = await startDaemon(['--slots', '1', '--threads', '1', '--seconds-per-step', '1e-5']);
    const fresh = await startDaemon(['--cache-bytes', '0']);
    try {
      // rows of 600 pixels, pieces from 256 (PIECE_MIN_PIXELS) up
      const scene = { mode: 'direct', camera: { width: 640, height: 30, fov: 60 }, crop: { x: 7, y: 3, width: 600, height: 5 } };
      const res = await postJson(`${slow.url}/v1/jobs`, scene);
      assert.equal(res.status, 202, await res.clone().text());
      const j = await res.json();
      await waitFor('the job to finish', async () => (await getJson(slow.url + j.url)).body.state === 'done', 30000, 50);
      const piecewise = Buffer.from(await (await fetch(slow.url + j.image_url)).arrayBuffer());
      const whole = await postJson(`${fresh.url}/v1/render`, scene);
      assert.equal(whole.status, 200);
      assert.deepEqual(Buffer.from(await whole.arrayBuffer()), piecewise);
    } finally {
      assert.equal((await slow.stop()).code, 0);
      assert.equal((await fresh.stop()).code, 0);
    }
  });
});

describe('other origins', () => {
  test('may GET and HEAD images but not POST jobs', async () => {
    const pre = await fetch(`${d.url}/v1/jobs`, { method: 'OPTIONS',
      headers: { Origin: 'https://elsewhere.example', 'Access-Control-Request-Method': 'POST' } });
    assert.equal(pre.status, 204);
    assert.doesNotMatch(pre.headers.get('access-control-allow-methods') || '', /POST/);
    const img = await fetch(`${d.url}/v1/render.png?camera.width=8&camera.height=8&integrator.method=exact`,
      { headers: { Origin: 'https://elsewhere.example' } });
    assert.equal(img.headers.get('access-control-allow-origin'), '*');
    const post = await fetch(`${d.url}/v1/estimate`, { method: 'POST',
      headers: { Origin: 'https://elsewhere.example', 'Content-Type': 'application/json' }, body: '{}' });
    assert.equal(post.headers.get('access-control-allow-origin'), null);
  });

  test('--cors-origins lets the named origins POST', async () => {
    const c = await startDaemon(['--cors-origins', 'https://ok.example']);
    try {
      const pre = await fetch(`${c.url}/v1/jobs`, { method: 'OPTIONS',
        headers: { Origin: 'https://ok.example', 'Access-Control-Request-Method': 'POST' } });
      assert.match(pre.headers.get('access-control-allow-methods'), /POST/);
      const post = await fetch(`${c.url}/v1/estimate`, { method: 'POST',
        headers: { Origin: 'https://ok.example', 'Content-Type': 'application/json' }, body: '{}' });
      assert.equal(post.headers.get('access-control-allow-origin'), 'https://ok.example');
      assert.match(post.headers.get('vary') || '', /Origin/);
    } finally { assert.equal((await c.stop()).code, 0); }
  });
});
