// jobs.test.mjs — the job lifecycle: 202 + Location, state and progress,
// the finished image, cancellation freeing the slot, and job errors.
import assert from 'node:assert/strict';
import { after, before, describe, test } from 'node:test';

import { expectProblem, getJson, metric, pngSize, postJson, sceneHasMode, slowScene, startDaemon, waitFor } from './helpers.mjs';

let d, hasMode;
before(async () => {
  d = await startDaemon(['--slots', '1', '--threads', '1', '--max-cost', '4e6', '--max-jobs', '3', '--jobs-per-client', '8']);
  hasMode = await sceneHasMode(d.url);
});
after(async () => { assert.equal((await d.stop()).code, 0); });

async function submit(scene) {
  const res = await postJson(d.url + '/v1/jobs', scene);
  const text = await res.text();
  assert.equal(res.status, 202, text);
  const job = JSON.parse(text);
  assert.equal(res.headers.get('location'), job.url);
  assert.equal(res.headers.get('retry-after'), '1');
  return job;
}

describe('jobs', () => {
  test('a job runs with progress 0-1, finishes, and serves its image', async () => {
    const job = await submit(slowScene(hasMode, 80, 45, { camera: { fov: 41 } }));
    assert.match(job.url, /^\/v1\/jobs\/[0-9a-f]{32}$/);
    assert.ok(['queued', 'running'].includes(job.state));
    assert.equal(job.image_url, job.url + '/image.png');
    const seen = [];
    const done = await waitFor('the job to finish', async () => {
      const { body } = await getJson(d.url + job.url);
      assert.ok(body.progress >= 0 && body.progress <= 1);
      if (body.state === 'running') seen.push(body.progress);
      return body.state === 'done' ? body : null;
    }, 30000, 40);
    assert.equal(done.progress, 1);
    assert.ok(seen.some(p => p > 0 && p < 1), `progress seen while running: ${seen}`);
    const img = await fetch(d.url + done.image_url);
    assert.equal(img.status, 200);
    assert.equal(img.headers.get('content-type'), 'image/png');
    assert.equal(img.headers.get('etag'), done.etag);
    // what made it, as a render's headers say
    assert.equal(img.headers.get('content-location'), done.canonical_url);
    assert.ok(['table', 'direct'].includes(img.headers.get('x-symray-mode')));
    assert.ok(Number(img.headers.get('x-symray-rays')) > 0);
    assert.match(img.headers.get('server-timing'), /render;dur=[0-9.]+/);
    assert.deepEqual(pngSize(Buffer.from(await img.arrayBuffer())), { width: 80, height: 45 });
    const again = await fetch(d.url + done.image_url, { headers: { 'If-None-Match': done.etag } });
    assert.equal(again.status, 304);
    // the same scene by GET is now a cache hit with the same ETag
    const get = await fetch(d.url + done.canonical_url);
    assert.equal(get.headers.get('x-cache'), 'hit');
    assert.equal(get.headers.get('etag'), done.etag);
    await get.arrayBuffer();
  });

  test('a job over the GET cost budget is accepted (jobs have their own budget)', async () => {
    const scene = slowScene(hasMode, 128, 72, { camera: { fov: 43 } }); // about 6.7e6 ray-steps estimated
    assert.equal((await expectProblem(await postJson(d.url + '/v1/render', scene), 422)).limit.name, 'max-cost');
    const job = await submit(scene);
    await waitFor('the big job', async () => (await getJson(d.url + job.url)).body.state === 'done', 30000);
  });

  test('DELETE cancels a running job, frees its slot, and forgets it', async () => {
    const job = await submit(slowScene(hasMode, 320, 180, { camera: { fov: 42 } }));
    await waitFor('the job to run', async () => {
      const { body } = await getJson(d.url + job.url);
      return body.state === 'running' && body.progress > 0;
    }, 20000, 30);
    const image = await fetch(d.url + job.image_url);
    assert.equal(image.headers.get('retry-after'), '1');
    await expectProblem(image, 409, { type: 'not-ready' });
    const del = await fetch(d.url + job.url, { method: 'DELETE' });
    assert.equal(del.status, 204);
    await expectProblem(await fetch(d.url + job.url), 404, { type: 'not-found' });
    await waitFor('the slot to be free', async () => (await metric(d.url, 'symray_renders_in_progress')) === 0, 3000, 20);
    // the only slot takes a new render at once
    const t0 = Date.now();
    const res = await fetch(`${d.url}/v1/render.png?camera.width=32&camera.height=18&integrator.method=exact`);
    assert.equal(res.status, 200);
    await res.arrayBuffer();
    assert.ok(Date.now() - t0 < 3000);
  });

  test('unknown jobs are 404; a bad job scene is the scene\'s problem', async () => {
    await expectProblem(await fetch(d.url + '/v1/jobs/0123456789abcdef0123456789abcdef'), 404);
    await expectProblem(await fetch(d.url + '/v1/jobs/nope/image.png'), 404);
    await expectProblem(await fetch(d.url + '/v1/jobs/nope', { method: 'DELETE' }), 404);
    await expectProblem(await postJson(d.url + '/v1/jobs', { camera: { fov: 200 } }), 422, { field: 'camera.fov' });
    await expectProblem(await postJson(d.url + '/v1/jobs', '{'), 400, { type: 'malformed-json' });
  });

  test('a full job table is 503 with Retry-After', async () => {
    const jobs = [];
    for (let k = 0; k < 3; k++) jobs.push(await submit(slowScene(hasMode, 320, 180, { camera: { fov: 50 + k } })));
    const res = await postJson(d.url + '/v1/jobs', slowScene(hasMode, 64, 36, { camera: { fov: 60 } }));
    assert.ok(Number(res.headers.get('retry-after')) >= 1);
    const body = await expectProblem(res, 503);
    assert.equal(body.limit.name, 'max-jobs');
    for (const job of jobs) assert.equal((await fetch(d.url + job.url, { method: 'DELETE' })).status, 204);
    await waitFor('every slot free', async () => (await metric(d.url, 'symray_renders_in_progress')) === 0, 3000, 20);
  });
});
