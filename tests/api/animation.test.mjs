// animation.test.mjs — films over HTTP: GET /v1/animation.webp answers an
// animated WebP an <img> plays (its ANIM and frame chunks, the canonical URL,
// ETag and 304, the cache), a film over --film-frame-pixels or the cost
// limits is a 422 naming the limit and pointing to jobs, a film's rule is a
// 422 naming its field, and a still refuses animation fields.
import assert from 'node:assert/strict';
import { after, before, describe, test } from 'node:test';

import { expectProblem, metric, postJson, startDaemon, waitFor } from './helpers.mjs';

let d;
before(async () => { d = await startDaemon(['--film-frame-pixels', '2000000']); });
after(async () => { assert.equal((await d.stop()).code, 0); });

const film = q => fetch(`${d.url}/v1/animation.webp?${q}`);
const small = 'camera.width=96&camera.height=54&animation.frames=6';

// The RIFF chunks of a WebP: [{id, size}], and the ANMF frames' count.
function chunks(buf) {
  assert.equal(buf.toString('latin1', 0, 4), 'RIFF');
  assert.equal(buf.toString('latin1', 8, 12), 'WEBP');
  assert.equal(buf.readUInt32LE(4) + 8, buf.length);
  const out = [];
  for (let at = 12; at + 8 <= buf.length;) {
    const id = buf.toString('latin1', at, at + 4), size = buf.readUInt32LE(at + 4);
    out.push({ id, size, at });
    at += 8 + size + (size & 1);
  }
  return out;
}

// The JSON of a PNG's "symray:scene" tEXt chunk.
function sceneChunk(png) {
  for (let at = 8; at + 12 <= png.length;) {
    const len = png.readUInt32BE(at), type = png.toString('latin1', at + 4, at + 8);
    if (type === 'tEXt') {
      const body = png.subarray(at + 8, at + 8 + len), nul = body.indexOf(0);
      if (body.toString('latin1', 0, nul) === 'symray:scene') return JSON.parse(body.toString('utf8', nul + 1));
    }
    at += 12 + len;
  }
  throw new Error('no symray:scene chunk');
}

describe('films', () => {
  test('a turn is an animated WebP of its frames, looping, at its size', async () => {
    const res = await film(`animation.path=turn&${small}`);
    assert.equal(res.status, 200, await res.clone().text());
    assert.equal(res.headers.get('content-type'), 'image/webp');
    const buf = Buffer.from(await res.arrayBuffer());
    const c = chunks(buf);
    assert.equal(c[0].id, 'VP8X');
    assert.ok(buf[c[0].at + 8] & 0x02, 'the animation flag is set');
    assert.equal(buf.readUIntLE(c[0].at + 12, 3) + 1, 96); // canvas width
    assert.equal(buf.readUIntLE(c[0].at + 15, 3) + 1, 54);
    const anim = c.find(x => x.id === 'ANIM');
    assert.ok(anim && buf.readUInt16LE(anim.at + 12) === 0, 'loops forever');
    assert.equal(c.filter(x => x.id === 'ANMF').length, 6);
  });

  test('a film has a canonical URL, an ETag that answers 304, and comes from the cache', async () => {
    const res = await film(`${small}&animation.path=zoom`);
    assert.equal(res.status, 200, await res.clone().text());
    assert.equal(res.headers.get('x-cache'), 'miss');
    const loc = res.headers.get('content-location'), etag = res.headers.get('etag');
    assert.ok(loc.startsWith('/v1/animation.webp?animation.frames=6&animation.path=zoom&'), loc);
    const again = await fetch(`${d.url}${loc}`);
    assert.equal(again.headers.get('x-cache'), 'hit');
    assert.deepEqual(Buffer.from(await again.arrayBuffer()), Buffer.from(await res.arrayBuffer()));
    const cached = await fetch(`${d.url}${loc}`, { headers: { 'If-None-Match': etag } });
    assert.equal(cached.status, 304);
  });

  test('a film over --film-frame-pixels is a 422 that names the limit and points to jobs', async () => {
    const body = await expectProblem(await film('camera.width=640&camera.height=360&animation.frames=10'), 422,
      { type: 'limit-exceeded', field: 'animation.frames' });
    assert.equal(body.limit.name, 'film-frame-pixels');
    assert.equal(body.limit.value, 2000000);
    assert.match(body.detail, /POST \/v1\/jobs/);
  });

  test("a film's rules name their field", async () => {
    await expectProblem(await film(`${small}&animation.path=zoom&animation.rungs=3`), 422,
      { type: 'invalid-scene', field: 'animation.rungs' });
    await expectProblem(await film(`${small}&animation.path=zoom&animation.from_rung=8`), 422,
      { field: 'animation.rungs' });
    await expectProblem(await film("camera.width=96&camera.height=54&animation.frames=1"), 422,
      { type: "out-of-range", field: "animation.frames" });
    await expectProblem(await film(`${small}&animation.lossless=maybe`), 422, { field: 'animation.lossless' });
  });

  test('a film job renders frame by frame: its WebP, and each frame the still of the scene in its chunk', async () => {
    const res = await postJson(`${d.url}/v1/jobs`, {
      camera: { width: 96, height: 54 }, sky: { kind: 'four-color' }, animation: { path: 'turn', frames: 4 },
    });
    assert.equal(res.status, 202, await res.clone().text());
    const job = await res.json();
    assert.equal(job.frames, 4);
    assert.ok(job.image_url.endsWith('/image.webp') && job.frame_url.endsWith('/frames/{k}.png'));
    await waitFor('the film job', async () => (await (await fetch(`${d.url}${job.url}`)).json()).state === 'done');
    const webp = await fetch(`${d.url}${job.image_url}`);
    assert.equal(webp.headers.get('content-type'), 'image/webp');
    assert.equal(chunks(Buffer.from(await webp.arrayBuffer())).filter(x => x.id === 'ANMF').length, 4);
    await expectProblem(await fetch(`${d.url}${job.url}/image.png`), 404, { type: 'not-found' });
    for (const k of [0, 3]) {
      const frame = await fetch(`${d.url}${job.frame_url.replace('{k}', k)}`);
      assert.equal(frame.status, 200, await frame.clone().text());
      const png = Buffer.from(await frame.arrayBuffer());
      const scene = sceneChunk(png);
      assert.equal(scene.animation.frames, 120, 'a frame is a still: its animation fields the defaults');
      const still = await postJson(`${d.url}/v1/render`, scene);
      assert.equal(still.status, 200, await still.clone().text());
      assert.deepEqual(Buffer.from(await still.arrayBuffer()), png);
    }
    await expectProblem(await fetch(`${d.url}${job.frame_url.replace('{k}', 4)}`), 404, { type: 'not-found' });
  });

  test('a cancelled film job frees its slot', async () => {
    const res = await postJson(`${d.url}/v1/jobs`, {
      camera: { width: 96, height: 54 }, animation: { path: 'infall', frames: 200 },
    });
    assert.equal(res.status, 202, await res.clone().text());
    const job = await res.json();
    await waitFor('the film job to run', async () => (await (await fetch(`${d.url}${job.url}`)).json()).state === 'running');
    assert.equal((await fetch(`${d.url}${job.url}`, { method: 'DELETE' })).status, 204);
    const t0 = Date.now();
    const still = await fetch(`${d.url}/v1/render.png?camera.width=32&camera.height=18`);
    assert.equal(still.status, 200, await still.clone().text());
    assert.ok(Date.now() - t0 < 20000, `the render waited ${Date.now() - t0} ms`);
    await expectProblem(await fetch(`${d.url}${job.url}`), 404, { type: 'not-found' });
    /* its worker stops within a frame: nothing is left running */
    await waitFor('the cancelled film to stop', async () => (await metric(d.url, 'symray_jobs{state="running"}')) === 0);
  });

  test('a still refuses animation fields, naming the one given', async () => {
    await expectProblem(await fetch(`${d.url}/v1/render.png?animation.fps=12`), 422,
      { type: 'invalid-scene', field: 'animation.fps' });
  });
});
