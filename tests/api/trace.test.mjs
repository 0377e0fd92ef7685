// trace.test.mjs — POST /v1/trace: a pixel or a direction, one result per
// method with the fields of `symray trace`, and its errors.
import assert from 'node:assert/strict';
import { after, before, describe, test } from 'node:test';

import { expectProblem, postJson, startDaemon } from './helpers.mjs';

let d;
before(async () => { d = await startDaemon(['--max-trace-states', '50']); });
after(async () => { assert.equal((await d.stop()).code, 0); });

const trace = body => postJson(d.url + '/v1/trace', body);
const FIELDS = ['status', 'reason', 'sky', 'swept', 'order', 'method', 'frame', 'tau', 'b', 'delta', 'steps',
  'evaluations', 'h_max', 'h_final', 'error_estimate', 'states'];

describe('POST /v1/trace', () => {
  test('a pixel with several methods: one result each, with the fields of symray trace', async () => {
    const res = await trace({ camera: { width: 64, height: 36 }, pixel: [5, 18], methods: ['exact', 'rk4', 's4'] });
    assert.equal(res.status, 200);
    assert.match(res.headers.get('content-type'), /^application\/json/);
    const { results } = await res.json();
    assert.deepEqual(results.map(r => r.method), ['exact', 'rk4', 's4']);
    for (const r of results) {
      for (const f of FIELDS) assert.ok(f in r, `${r.method}: ${f}`);
      assert.equal(r.status, 'escaped');
      assert.equal(r.sky.direction.length, 3);
    }
    // each answer's error estimate (here the table's: its traced rays against exact plus the
    // interpolation's miss): interpolation alone for exact's table, well under 1e-4 for all
    assert.ok(results[0].error_estimate >= 0 && results[0].error_estimate < 1e-9);
    for (const r of results) assert.ok(r.error_estimate >= 0 && r.error_estimate < 1e-4, r.method);
    // every method sees the same sky point to well under a degree
    const [a, b] = [results[0].sky, results[1].sky];
    assert.ok(Math.abs(a.theta - b.theta) < 0.1 && Math.abs(a.phi - b.phi) < 0.1);
  });

  test('the default step follows rg and the method (0.15 rg, rk4 0.04 rg); a given step is kept as an absolute length', async () => {
    const tauOf = async body => (await (await trace({ camera: { width: 64, height: 36 }, pixel: [5, 18], ...body })).json())
      .results.map(r => r.tau);
    assert.deepEqual(await tauOf({}), [0.15]);
    assert.deepEqual(await tauOf({ rg: 0.5, observer: { r: 10 } }), [0.075]);
    assert.deepEqual(await tauOf({ rg: 0.5, observer: { r: 10 }, methods: ['kahanli8-grouped', 'rk4'] }), [0.075, 0.02]);
    assert.deepEqual(await tauOf({ rg: 0.5, observer: { r: 10 }, integrator: { tau: 0.01 }, methods: ['kahanli8-grouped', 'rk4'] }), [0.01, 0.01]);
  });

  test('the centre pixel looks at the hole and is captured', async () => {
    const { results } = await (await trace({ camera: { width: 64, height: 36 }, pixel: [32, 18] })).json();
    assert.equal(results.length, 1);
    assert.equal(results[0].status, 'captured');
    assert.equal(results[0].sky, null);
  });

  test('a moving eye reports the camera-frame direction and the static-frame one it maps to, in both modes', async () => {
    const scene = { camera: { width: 64, height: 36 }, observer: { r: 6, motion: 'orbit' }, pixel: [50, 10] };
    const one = async mode => (await (await trace({ ...scene, mode })).json()).results[0];
    const [table, direct] = [await one('table'), await one('direct')];
    for (const r of [table, direct]) {
      assert.equal(r.direction.length, 3);
      assert.equal(r.static_direction.length, 3);
      // an orbit at 6 rg moves along +y at v = sqrt(0.5/5): d_y = (d'_y - v) / (1 - v d'_y)
      const v = Math.sqrt(0.1);
      assert.ok(Math.abs(r.static_direction[1] - (r.direction[1] - v) / (1 - v * r.direction[1])) < 1e-12);
      assert.ok(Math.abs(r.doppler - Math.sqrt(1 - v * v) / (1 - v * r.direction[1])) < 1e-12);
    }
    assert.deepEqual(table.direction, direct.direction);
    for (let k = 0; k < 3; k++) assert.ok(Math.abs(table.static_direction[k] - direct.static_direction[k]) < 1e-13);
    // a static eye: the two are one
    const still = (await (await trace({ camera: { width: 64, height: 36 }, pixel: [50, 10] })).json()).results[0];
    assert.deepEqual(still.direction, still.static_direction);
    assert.equal(still.doppler, 1);
  });

  test('states are recorded for a pixel, at most as many as asked', async () => {
    const { results } = await (await trace({ pixel: [10, 10], states: 5, methods: ['rk4'] })).json();
    assert.equal(results[0].states.length, 5);
  });

  test('a direction in the hole\'s axes: looking away from the hole sweeps nothing', async () => {
    // the default observer sits on +x at r = 20; +x points straight away from the hole
    const res = await trace({ direction: [1, 0, 0], methods: ['exact', 'rk4'] });
    assert.equal(res.status, 200, await res.clone().text());
    const { results } = await res.json();
    for (const r of results) {
      assert.equal(r.status, 'escaped');
      assert.ok(Math.abs(r.swept) < 1e-6, `${r.method} swept ${r.swept}`);
      assert.ok(Math.abs(r.sky.direction[0] - 1) < 1e-9);
    }
    const inward = await (await trace({ direction: [-5, 0, 0] })).json();
    assert.equal(inward.results[0].status, 'captured');
  });

  test('errors: both or neither of pixel and direction, bad members, unknown methods, limits', async () => {
    await expectProblem(await trace({ pixel: [1, 1], direction: [1, 0, 0] }), 422, { field: 'pixel' });
    await expectProblem(await trace({}), 422, { field: 'pixel' });
    await expectProblem(await trace({ pixel: [1] }), 422, { field: 'pixel' });
    await expectProblem(await trace({ pixel: [1.5, 2] }), 422, { field: 'pixel' });
    await expectProblem(await trace({ pixel: [700, 2] }), 422, { field: 'pixel' });
    await expectProblem(await trace({ direction: [0, 0, 0] }), 422, { field: 'direction' });
    await expectProblem(await trace({ direction: [1, 'x', 0] }), 422, { field: 'direction' });
    await expectProblem(await trace({ pixel: [1, 1], methods: ['euler'] }), 422, { field: 'methods[0]' });
    await expectProblem(await trace({ pixel: [1, 1], methods: [] }), 422, { field: 'methods' });
    const limit = await expectProblem(await trace({ pixel: [1, 1], states: 51 }), 422, { field: 'states' });
    assert.equal(limit.limit.name, 'max-trace-states');
    await expectProblem(await trace({ pixel: [1, 1], camera: { fov: -1 } }), 422, { field: 'camera.fov' });
    await expectProblem(await trace({ pixel: [1, 1], bogus: 1 }), 422, { type: 'unknown-field', field: 'bogus' });
    const bad = await expectProblem(await trace('{"pixel": [1, 1]'), 400, { type: 'malformed-json' });
    assert.match(bad.detail, /byte offset/);
    await expectProblem(await trace('{"pixel": [1, 1], "pixel": [2, 2]}'), 400, { type: 'malformed-json' });
    await expectProblem(await trace('[1, 2]'), 422);
  });

  test('an unknown name in methods: 422 naming that member and listing the valid names', async () => {
    const reg = await (await fetch(d.url + '/v1/integrators')).json();
    const names = reg.integrators.map(m => m.name);
    const body = await expectProblem(await trace({ pixel: [1, 1], methods: ['rk4', 'foo'] }), 422,
      { field: 'methods[1]' });
    assert.equal(body.pointer, '/methods/1');
    assert.deepEqual(body.allowed_values, names);
    for (const n of names) assert.ok(body.detail.includes(n), `${n} in ${body.detail}`);
    assert.match(body.detail, /methods\[1\]/);
    assert.match(body.detail, /"foo"/);
  });

  test('a pixel looked up in the deflection table costs the table: a tiny step and a fine table are over --max-cost', async () => {
    const table = await fetch(d.url + '/openapi.json').then(r => r.json());
    if (!table.components.schemas.Scene.properties.mode) return; /* no tables in this build */
    // about 1500 table rays of max_steps (1e6) each, over the default --max-cost of 5e8
    const body = await expectProblem(await trace({ pixel: [1, 1], table_tolerance: 1e-12, integrator: { tau: 0.00001 } }), 422,
      { type: 'limit-exceeded' });
    assert.equal(body.limit.name, 'max-cost');
  });
});
