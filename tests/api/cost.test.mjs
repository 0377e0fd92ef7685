// cost.test.mjs — the cost estimate behind --max-cost against what renders
// take: for each scene the estimated steps per ray (GET /v1/estimate's
// ray_steps, which the refusal of a daemon whose budget is 1 quotes too) must
// be at least the measured mean steps per ray (X-Symray-Steps /
// X-Symray-Rays of a direct render) and at most 3 times it.
import assert from 'node:assert/strict';
import { after, before, describe, test } from 'node:test';

import { expectProblem, sceneHasMode, startDaemon } from './helpers.mjs';

let estimator, renderer, direct;
before(async () => {
  [estimator, renderer] = await Promise.all([startDaemon(['--max-cost', '1']), startDaemon(['--cache-bytes', '0'])]);
  direct = (await sceneHasMode(renderer.url)) ? '&mode=direct' : '';
});
after(async () => {
  assert.equal((await estimator.stop()).code, 0);
  assert.equal((await renderer.stop()).code, 0);
});

const query = extra => `camera.width=16&camera.height=9${direct}${extra}`;

async function estimated(extra) {
  const body = await expectProblem(await fetch(`${estimator.url}/v1/render.png?${query(extra)}`), 422,
    { type: 'limit-exceeded' });
  assert.equal(body.limit.name, 'max-cost');
  const est = await (await fetch(`${estimator.url}/v1/estimate?${query(extra)}`)).json();
  assert.equal(est.admitted, false);
  assert.deepEqual(est.limit, { name: 'max-cost', value: 1, field: '' });
  assert.equal(Number(/x (\d+) steps each/.exec(body.detail)[1]), est.steps_per_ray, 'the refusal quotes the estimate');
  return est.ray_steps;
}

async function measured(extra) {
  const res = await fetch(`${renderer.url}/v1/render.png?${query(extra)}`);
  assert.equal(res.status, 200, await res.clone().text());
  await res.arrayBuffer();
  return Number(res.headers.get('x-symray-steps')) / Number(res.headers.get('x-symray-rays'));
}

describe('the cost estimate brackets the measured steps per ray', () => {
  const scenes = {
    'the default scene (kahanli8-grouped, hybrid, tau 0.15 rg)': '',
    'a hybrid step ten times smaller': '&integrator.tau=0.015',
    'yoshida6-grouped at its own default step (0.04 rg)': '&integrator.method=yoshida6-grouped',
    'rk4, whose hybrid step grows only like r': '&integrator.method=rk4',
    'rg = 0.5 (the default step follows rg)': '&rg=0.5',
    'rg = 0.5 with the paper\'s tau = 0.01': '&rg=0.5&integrator.tau=0.01',
    'a sky sphere at 1e6': '&sky.radius=1e6',
    'dopri5 at its default tolerance': '&integrator.method=dopri5',
    'dopri5 at tolerance 1e-6': '&integrator.method=dopri5&integrator.tolerance=1e-6',
    'dopri5 at tolerance 1e-13': '&integrator.method=dopri5&integrator.tolerance=1e-13',
    'dopri5: the first step hardly matters': '&integrator.method=dopri5&integrator.tau=0.0004',
  };
  for (const [name, extra] of Object.entries(scenes))
    test(name, async () => {
      const [est, mean] = await Promise.all([estimated(extra), measured(extra)]);
      assert.ok(est >= mean && est <= 3 * mean, `estimated ${est} steps per ray, measured ${mean.toFixed(1)}`);
    });

  test('the estimate never exceeds integrator.max_steps', async () => {
    assert.equal(await estimated('&integrator.tau=0.0001&integrator.max_steps=5000'), 5000);
  });
});

// The table's part of the estimate (GET /v1/estimate's table_steps) against
// what building the table traced (X-Symray-Steps of an 8 x 8 render in mode
// table: the table's rays, each pixel a lookup), over table_tolerance x
// methods of orders 2 to 8 and adaptive x tau: at least that and at most 3x.
describe('the table\'s cost follows its real size (tolerance, method, tau)', () => {
  const tolerances = [1e-5, 1e-9, 1e-12];
  const methods = ['kahanli8-grouped', 'yoshida6-grouped', 's2', 'rk4', 'dopri5'];
  const taus = ['', '&integrator.tau=0.1'];
  test(`${tolerances.length * methods.length * taus.length} tables: estimate / traced in [1, 3]`, async t => {
    if (!direct) { t.skip('no mode table in this build'); return; }
    const out = [];
    for (const tol of tolerances)
      for (const m of methods)
        for (const tau of taus) {
          const q = `camera.width=8&camera.height=8&mode=table&table_tolerance=${tol}&integrator.method=${m}${tau}`;
          const est = await (await fetch(`${renderer.url}/v1/estimate?${q}`)).json();
          const res = await fetch(`${renderer.url}/v1/render.png?${q}`);
          assert.equal(res.status, 200, await res.clone().text());
          await res.arrayBuffer();
          const traced = Number(res.headers.get('x-symray-steps'));
          out.push({ q, ratio: est.table_steps / traced, traced, est: est.table_steps });
        }
    const bad = out.filter(o => !(o.ratio >= 1 && o.ratio <= 3));
    assert.deepEqual(bad, [], bad.map(o => `${o.q}: estimate ${o.est}, traced ${o.traced}`).join('\n'));
  });
});
