/* view.test.mjs — the page's view maths (web/view.mjs) under node, without a
 * browser: yaw, pitch and roll against camera.forward and camera.up, the
 * camera's pixel directions, the shadow's edge, and the canonical query
 * checked against a live daemon's Content-Location. The field table comes
 * from that daemon's /openapi.json, as it does in the page.
 * Run: node --test tests/web/view.test.mjs
 *
 *   SYMRAY_SERVE_CMD  the command that serves ("/path/symray serve"); ctest
 *                     sets it. Default: build/symray serve.
 */
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
if (!process.env.SYMRAY_SERVE_CMD && !process.env.SYMRAY_SERVE)
  process.env.SYMRAY_SERVE_CMD = `${path.join(root, 'build', 'symray')} serve`;
const { startDaemon } = await import('../api/helpers.mjs');
const { loadParams, params } = await import('../../web/params.mjs');
const view = await import('../../web/view.mjs');
const { VIEW_PARAMS, cameraOf, directionAt, queryOf, sceneJson, shadowRadius, viewFromVectors, viewVectors } = view;

let d;
before(async () => {
  d = await startDaemon();
  loadParams(await (await fetch(`${d.url}/openapi.json`)).json(), VIEW_PARAMS);
});
after(async () => { if (d) assert.equal((await d.stop()).code, 0); });

const DEG = Math.PI / 180;
/* The observer's position for colatitude θ and longitude φ (degrees), README's axes. */
const position = (th, ph) => [Math.sin(th * DEG) * Math.cos(ph * DEG), Math.sin(th * DEG) * Math.sin(ph * DEG), Math.cos(th * DEG)];
const closeTo = (a, b, tol = 1e-12) => a.every((x, i) => Math.abs(x - b[i]) <= tol);
const assertVec = (a, b, what, tol) => assert.ok(closeTo(a, b, tol), `${what}: [${a}] is not [${b}]`);
const dotp = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];

/* Values for an observer on the equator at φ = 0 (on +x), looking as told. */
const scene = (o = {}) => Object.assign({ rg: '1', 'observer.r': '20', 'observer.theta': '90', 'observer.phi': '0',
  'camera.fov': '60', 'camera.width': '640', 'camera.height': '360', 'view.yaw': '0', 'view.pitch': '0', 'view.roll': '0' }, o);

test('with yaw 0 and pitch 0 the camera looks at the hole, from anywhere', () => {
  for (const [th, ph] of [[90, 0], [30, 45], [150, -120], [0.5, 10], [90, 180]]) {
    const v = scene({ 'observer.theta': th, 'observer.phi': ph });
    const toHole = position(th, ph).map(x => -x);
    assertVec(viewVectors(v).forward, toHole, `forward at θ ${th}, φ ${ph}`);
    const cam = cameraOf(v);
    assertVec(directionAt(cam, cam.W / 2, cam.H / 2), toHole, 'the image centre');
  }
});

test('from the equator, up is +z and right is the direction of increasing φ', () => {
  const cam = cameraOf(scene());
  assertVec(cam.u, [0, 0, 1], 'up');
  assertVec(cam.right, [0, 1, 0], 'right');
});

test('a yaw of 90° looks right, a pitch of 90° looks up', () => {
  assertVec(viewVectors(scene({ 'view.yaw': '90' })).forward, [0, 1, 0], 'yaw 90', 1e-15);
  assertVec(viewVectors(scene({ 'view.yaw': '-90' })).forward, [0, -1, 0], 'yaw -90', 1e-15);
  assertVec(viewVectors(scene({ 'view.pitch': '90' })).forward, [0, 0, 1], 'pitch 90', 1e-15);
});

test('a roll of 90° turns the camera\'s up into its right', () => {
  const level = cameraOf(scene()), rolled = cameraOf(scene({ 'view.roll': '90' }));
  assertVec(rolled.f, level.f, 'forward stays');
  assertVec(rolled.u, level.right, 'up becomes the old right');
  assertVec(rolled.right, level.u.map(x => -x), 'right becomes the old down');
});

test('yaw, pitch and roll round-trip through camera.forward and camera.up', () => {
  for (const [th, ph] of [[90, 0], [30, 45], [150, -120], [0.5, 10]])
    for (const [yaw, pitch, roll] of [[0, 0, 30], [20, -10, 0], [-135, 60, -170], [5, 85, 45], [179, -89, 179]]) {
      const v = scene({ 'observer.theta': th, 'observer.phi': ph, 'view.yaw': yaw, 'view.pitch': pitch, 'view.roll': roll });
      const w = viewVectors(v), back = viewFromVectors(v, w.forward, w.up);
      for (const [k, want] of Object.entries({ yaw, pitch, roll }))
        assert.ok(Math.abs(back[k] - want) < 1e-9, `${k} ${back[k]} for ${want} at θ ${th}, φ ${ph}`);
    }
});

test('the left and right edges of the image are half the field of view from its centre', () => {
  for (const fov of [1, 60, 120]) {
    const cam = cameraOf(scene({ 'camera.fov': String(fov) }));
    for (const px of [0, cam.W]) {
      const d = directionAt(cam, px, cam.H / 2);
      assert.ok(Math.abs(Math.acos(dotp(d, cam.f)) / DEG - fov / 2) < 1e-9, `fov ${fov}, px ${px}`);
      assert.equal(Math.sign(dotp(d, cam.right)), px === 0 ? -1 : 1, 'the left edge is to the left');
    }
  }
});

test('the top row looks up: pixel rows count down from the top', () => {
  const cam = cameraOf(scene());
  assert.ok(dotp(directionAt(cam, cam.W / 2, 0), cam.u) > 0);
  assert.ok(dotp(directionAt(cam, cam.W / 2, cam.H), cam.u) < 0);
});

test('the shadow\'s edge is 90° away at the photon sphere and 45° at r = 3 rg; no hole, no shadow', () => {
  /* sin ψ = (3√3/2)(rg/r)√(1 − rg/r): at r = 1.5 rg it is 1, at r = 3 rg √2/2. */
  assert.ok(Math.abs(shadowRadius({ rg: '1', 'observer.r': '1.5' }) - 90) < 1e-9);
  assert.ok(Math.abs(shadowRadius({ rg: '2', 'observer.r': '6' }) - 45) < 1e-9);
  assert.ok(shadowRadius({ rg: '1', 'observer.r': '1.2' }) > 90, 'inside the photon sphere the shadow is most of the sky');
  assert.equal(shadowRadius({ rg: '0', 'observer.r': '20' }), null);
});

/* Every field at its default, as the page starts, then `o`. */
const defaults = o => {
  const v = {};
  for (const [p, info] of params) v[p] = info.def;
  return Object.assign(v, o);
};
/* Two query values that say the same: the same text, or the same numbers. */
const sameText = (a, b) => a === b || (a.split(',').length === b.split(',').length &&
  a.split(',').every((x, i) => x !== '' && Number(x) === Number(b.split(',')[i])));
const contentLocation = async q => {
  const res = await fetch(`${d.url}/v1/render.png?${q}`);
  await res.arrayBuffer();
  assert.equal(res.status, 200, q);
  return res.headers.get('content-location');
};

test('the query drops defaults and sorts its keys as the service\'s Content-Location does, with the same values', async () => {
  const small = { 'camera.width': '32', 'camera.height': '18' };
  const cases = [
    {},
    { 'sky.kind': 'grid', 'camera.fov': '45.5', 'observer.theta': '60' },
    { 'camera.fov': '60.0', 'sky.radius': 'inf', 'sky.kind': 'stars', 'integrator.method': 's4' }, /* defaults, spelt otherwise */
    { 'sky.radius': '100', 'observer.r': '12', 'table_tolerance': '1e-8', 'integrator.step': 'fixed' },
    { 'view.yaw': '10' },
    { 'view.yaw': '-30', 'view.pitch': '12.5', 'view.roll': '20', 'camera.fov': '20' },
  ];
  for (const o of cases) {
    const q = queryOf(defaults(Object.assign({}, o, small)));
    const canon = new URL(await contentLocation(q), d.url);
    assert.equal(canon.pathname, '/v1/render.png');
    const ours = [...new URLSearchParams(q)], theirs = [...canon.searchParams];
    assert.deepEqual(ours.map(e => e[0]), theirs.map(e => e[0]), `the same keys in the same order for ${JSON.stringify(o)}`);
    /* The values are the same; the service spells numbers its own way (1e-8 as 1e-08). */
    ours.forEach(([k, t], i) => assert.ok(sameText(t, theirs[i][1]), `${k}: ${t} against ${theirs[i][1]}`));
  }
  assert.equal(queryOf(defaults({})), '', 'the default scene has no query');
});

test('the scene as JSON is the same scene as the query (the same ETag)', async () => {
  for (const o of [{ 'sky.kind': 'four-color', 'sky.radius': '50', 'integrator.method': 'rk4', 'integrator.step': 'fixed' },
    { 'view.yaw': '15', 'view.pitch': '-5', 'view.roll': '3', 'camera.samples': '2', 'observer.phi': '30' }]) {
    const v = defaults(Object.assign({ 'camera.width': '32', 'camera.height': '18' }, o));
    const byQuery = await fetch(`${d.url}/v1/render.png?${queryOf(v)}`);
    const byJson = await fetch(`${d.url}/v1/render`, { method: 'POST', headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify(sceneJson(v)) });
    await Promise.all([byQuery.arrayBuffer(), byJson.arrayBuffer()]);
    assert.equal(byJson.status, 200, JSON.stringify(o));
    assert.ok(byQuery.headers.get('etag'), 'an ETag');
    assert.equal(byJson.headers.get('etag'), byQuery.headers.get('etag'), JSON.stringify(o));
  }
});
