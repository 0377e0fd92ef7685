// estimate.test.mjs — POST and GET /v1/estimate: the core's cost estimate of
// a scene and whether a render or a job of it would be admitted, the same
// decision /v1/render and /v1/jobs then take; and GET /v1/integrators gives
// the bytes `symray integrators --json` prints.
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { after, before, describe, test } from 'node:test';

import { expectProblem, postJson, startDaemon } from './helpers.mjs';

let d;
before(async () => { d = await startDaemon(['--max-cost', '5e7', '--job-max-cost', '2e8', '--max-pixels', '300000']); });
after(async () => { assert.equal((await d.stop()).code, 0); });

const estimate = q => fetch(`${d.url}/v1/estimate?${q}`).then(r => r.json());

describe('/v1/estimate', () => {
  test('a table scene costs its pixels plus the table; a direct one pixels times steps', async () => {
    const t = await estimate('camera.width=64&camera.height=36');
    assert.equal(t.mode, 'table');
    assert.equal(t.rays, 64 * 36);
    assert.equal(t.steps_per_ray, 1);
    assert.ok(t.table_steps > 0);
    assert.equal(t.cost, t.rays + t.table_steps);
    const dd = await estimate('camera.width=64&camera.height=36&mode=direct');
    assert.equal(dd.mode, 'direct');
    assert.equal(dd.steps_per_ray, dd.ray_steps);
    assert.equal(dd.table_steps, 0);
    assert.equal(dd.cost, dd.rays * dd.ray_steps);
    assert.equal(dd.ray_steps, t.ray_steps, 'the same ray');
    const global = await estimate('camera.width=8&camera.height=8&integrator.method=rk4&integrator.frame=global');
    assert.equal(global.mode, 'direct', 'frame global renders direct, and the estimate knows it');
  });

  test('POST takes the same scene as JSON and answers the same', async () => {
    const a = await estimate('camera.width=64&camera.height=36&observer.r=8&mode=direct');
    const b = await (await postJson(`${d.url}/v1/estimate`, { camera: { width: 64, height: 36 }, observer: { r: 8 },
      mode: 'direct' })).json();
    assert.deepEqual(a, b);
  });

  test('admitted follows the render\'s own limit decision, and names the limit when not', async () => {
    const cases = ['camera.width=64&camera.height=36', 'camera.width=300&camera.height=300&mode=direct&integrator.tau=0.04',
      'camera.width=600&camera.height=600', 'camera.width=200&camera.height=100&mode=direct&camera.samples=2'];
    for (const q of cases) {
      const e = await estimate(q);
      const render = await fetch(`${d.url}/v1/render.png?${q}`);
      if (e.admitted) {
        assert.equal(e.limit, null, q);
        assert.equal(render.status, 200, q);
      } else {
        const p = await expectProblem(render, 422, { type: 'limit-exceeded' });
        assert.deepEqual(e.limit, { ...p.limit, field: p.field ?? '' }, q);
      }
      await render.arrayBuffer().catch(() => {});
    }
    const e = await estimate('camera.width=300&camera.height=300&mode=direct&integrator.tau=0.04');
    assert.deepEqual([e.admitted, e.limit], [false, { name: 'max-cost', value: 5e7, field: '' }]);
    assert.deepEqual(e.job, { admitted: true, limit: null }, 'a job has the larger budget');
    const big = await estimate('camera.width=600&camera.height=600');
    assert.deepEqual(big.limit, { name: 'max-pixels', value: 300000, field: 'camera.width' });
    assert.equal(big.job.admitted, false);
  });

  test('a render that cannot finish before --deadline is refused up front, naming the deadline', async () => {
    const slow = await startDaemon(['--seconds-per-step', '1e-6', '--deadline', '1', '--threads', '2']);
    try {
      const q = 'camera.width=100&camera.height=100&mode=direct&integrator.tau=0.04';
      const e = await (await fetch(`${slow.url}/v1/estimate?${q}`)).json();
      assert.ok(Math.abs(e.seconds - e.cost * 1e-6 / 2) < 1e-9 * e.seconds, `seconds ${e.seconds}, cost ${e.cost}`);
      assert.deepEqual(e.limit, { name: 'deadline', value: 1, field: '' });
      const t0 = Date.now();
      const p = await expectProblem(await fetch(`${slow.url}/v1/render.png?${q}`), 422, { type: 'limit-exceeded' });
      assert.ok(Date.now() - t0 < 1000, 'refused before any work');
      assert.deepEqual(p.limit, { name: 'deadline', value: 1 });
      assert.match(p.detail, /estimated time is [0-9.]+ s/);
      const ok = await fetch(`${slow.url}/v1/render.png?camera.width=16&camera.height=9&mode=direct`);
      assert.equal(ok.status, 200, 'a small one still renders');
      await ok.arrayBuffer();
    } finally { assert.equal((await slow.stop()).code, 0); }
  });

  test('a bad scene is the same problem as a render of it', async () => {
    const a = await expectProblem(await fetch(`${d.url}/v1/estimate?camera.fov=500`), 422, { field: 'camera.fov' });
    const b = await expectProblem(await fetch(`${d.url}/v1/render.png?camera.fov=500`), 422, { field: 'camera.fov' });
    assert.equal(a.type, b.type);
    assert.equal(a.detail, b.detail);
    await expectProblem(await postJson(`${d.url}/v1/estimate`, '{"rg":'), 400, { type: 'malformed-json' });
  });
});

describe('the integrator registry has one JSON', () => {
  test('GET /v1/integrators answers the bytes of `symray integrators --json`', async () => {
    const http = await (await fetch(`${d.url}/v1/integrators`)).text();
    const cli = spawnSync(process.env.SYMRAY, ['integrators', '--json'], { encoding: 'utf8' });
    assert.equal(cli.status, 0, cli.stderr);
    assert.equal(cli.stdout, http + '\n');
  });
});
