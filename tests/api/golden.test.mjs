// golden.test.mjs — behaviour that refactoring must not move, kept as golden
// files in tests/golden/:
//  - errors.json: for every field of the parameter table (read from
//    /openapi.json), the answer to values outside its range and of the wrong
//    type — over GET /v1/render.png (text), POST /v1/render (JSON) and
//    `symray render --set` (text) — plus the rules that tie fields together,
//    the server's limits, malformed bodies and trace members: status, problem
//    type, field, pointer, detail and the bounds (allowed, minimum, maximum,
//    ...) over HTTP; exit code and message for the CLI.
//  - pixels.json: SHA-256 of the decoded RGB pixels (not the PNG bytes: the
//    PNG's scene chunk changes whenever a field is added) of a fixed list of
//    scenes, rendered by the CLI and, for a few, over HTTP.
// A case in the table but not in the golden file fails too: a new field adds
// its lines deliberately. GOLDEN_WRITE=1 rewrites both files (say why in the
// commit when an answer or a pixel changes).
import assert from 'node:assert/strict';
import { spawnSync } from 'node:child_process';
import { createHash } from 'node:crypto';
import { readFileSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';
import { fileURLToPath } from 'node:url';

import { decodePngRgb, postJson, startDaemon } from './helpers.mjs';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const GOLDEN = path.join(HERE, '..', 'golden');
const WRITE = process.env.GOLDEN_WRITE === '1';
const SYMRAY = process.env.SYMRAY;

let d, paramsByPath;
before(async () => {
  // Limits set so that each one can be hit by a small request.
  d = await startDaemon(['--max-pixels', '300000', '--max-samples', '3', '--max-steps', '1000000', '--max-cost', '5e7',
    '--max-trace-states', '100']);
  const doc = await (await fetch(d.url + '/openapi.json')).json();
  // every scene field a request can carry: a film's (GET /v1/animation.webp) include a still's
  paramsByPath = new Map(doc.paths['/v1/animation.webp'].get.parameters.map(p => [p.name, p.schema]));
});
after(async () => { assert.equal((await d.stop()).code, 0); });

function load(name) {
  try { return JSON.parse(readFileSync(path.join(GOLDEN, name), 'utf8')); } catch { return {}; }
}
function save(name, obj) {
  const sorted = Object.fromEntries(Object.keys(obj).sort().map(k => [k, obj[k]]));
  writeFileSync(path.join(GOLDEN, name), JSON.stringify(sorted, null, 1) + '\n');
}

// ------------------------------------------------------------ the cases

// Values that break one field's own rule, from its schema: [label, text for
// a query / --set, value for a JSON body].
function badValues(schema) {
  const types = [].concat(schema.type);
  const out = [];
  if (types.includes('number') || types.includes('integer')) {
    const lo = schema.minimum ?? schema.exclusiveMinimum, hi = schema.maximum;
    out.push(['above', String(hi * 2 + 1), hi * 2 + 1]);
    out.push(['below', String(schema.exclusiveMinimum !== undefined ? lo : lo - 1),
      schema.exclusiveMinimum !== undefined ? lo : lo - 1]);
    out.push(['not-a-number', 'abc', 'abc']);
    if (types.includes('integer')) out.push(['fraction', '1.5', 1.5]);
  } else if (types.includes('array')) {
    out.push(['component-above', `${schema.items.maximum * 10},0,0`, [schema.items.maximum * 10, 0, 0]]);
    out.push(['two-components', '1,2', [1, 2]]);
    out.push(['not-numbers', 'a,b,c', ['a', 'b', 'c']]);
  } else if (schema.enum) {
    out.push(['not-a-choice', 'nope', 'nope']);
    out.push(['a-number', '5', 5]);
  } else if (types.includes('string')) {
    out.push(['too-long', 'a'.repeat((schema.maxLength ?? 63) + 1), 'a'.repeat((schema.maxLength ?? 63) + 1)]);
    out.push(['a-number', null, 5]);
  }
  return out;
}

// Scenes that break a rule between fields, or a server limit: [label, query].
const RULES = [
  ['observer-inside-rg', 'observer.r=0.5'],
  ['observer-at-rg', 'rg=2&observer.r=2'],
  ['sky-inside-observer', 'sky.radius=10'],
  ['forward-zero', 'camera.forward=0,0,0'],
  ['up-zero', 'camera.up=0,0,0'],
  ['pixels-over-core-limit', 'camera.width=16384&camera.height=16384'],
  ['pixels-over-server-limit', 'camera.width=1000&camera.height=1000'],
  ['samples-over-server-limit', 'camera.samples=4'],
  ['cost-over-limit', 'camera.width=300&camera.height=300&mode=direct'],
  ['image-sky-without-name', 'sky.kind=image'],
  ['image-sky-unknown', 'sky.kind=image&sky.image=nosuchsky'],
  ['image-name-traversal', 'sky.kind=image&sky.image=..%2Fetc'],
  ['image-name-dot-dot', 'sky.image=a..b'],
  ['frame-unsupported', 'integrator.method=yoshida6-grouped&integrator.frame=global'],
  ['crop-one-side', 'crop.width=10'],
  ['crop-outside', 'camera.width=64&camera.height=36&crop.x=70&crop.width=4&crop.height=4'],
  ['crop-too-wide', 'camera.width=64&camera.height=36&crop.x=60&crop.width=10&crop.height=4'],
  ['crop-offset-without-crop', 'crop.x=5'],
  ['disk-without-hole', 'disk.kind=thin&rg=0'],
  ['disk-inner-above-outer', 'disk.kind=thin&disk.inner=20&disk.outer=10&observer.r=40'],
  ['disk-inside-photon-sphere', 'disk.kind=thin&disk.inner=1.2&disk.emission=uniform'],
  ['disk-page-thorne-inside-isco', 'disk.kind=thin&disk.inner=2'],
  ['disk-beyond-sky', 'disk.kind=thin&sky.radius=12&observer.r=11&observer.theta=30'],
  ['eye-in-disk', 'disk.kind=thin&observer.r=10'],
  ['redshift-without-disk', 'output=redshift'],
  ['orbit-at-photon-sphere', 'observer.motion=orbit&observer.r=1.5'],
  ['orbit-at-pole', 'observer.motion=orbit&observer.theta=0'],
  ['velocity-missing', 'observer.motion=velocity'],
  ['velocity-with-another-motion', 'observer.motion=infall&observer.velocity=0.1,0,0'],
  ['velocity-not-slower-than-light', 'observer.motion=velocity&observer.velocity=0.6,0.8,0'],
  ['unknown-field', 'camera.zoom=2'],
  ['unknown-group', 'lens.kind=fish'],
  ['repeated-parameter', 'camera.fov=30&camera.fov=40'],
  ['parameter-without-value', 'camera.fov'],
];

// Bodies of POST /v1/render and /v1/trace: [label, route, body text].
const BODIES = [
  ['render-malformed', '/v1/render', '{"camera": {"fov": 30'],
  ['render-not-object', '/v1/render', '[1, 2]'],
  ['render-group-not-object', '/v1/render', '{"camera": 5}'],
  ['render-duplicate-key', '/v1/render', '{"rg": 1, "rg": 2}'],
  ['render-unknown-field', '/v1/render', '{"camera": {"zoom": 2}}'],
  ['trace-malformed', '/v1/trace', '{"pixel": [1, 2'],
  ['trace-no-pixel', '/v1/trace', '{}'],
  ['trace-both', '/v1/trace', '{"pixel": [1, 2], "direction": [1, 0, 0]}'],
  ['trace-pixel-type', '/v1/trace', '{"pixel": "a"}'],
  ['trace-pixel-range', '/v1/trace', '{"pixel": [-1, 2]}'],
  ['trace-pixel-outside', '/v1/trace', '{"pixel": [640, 0]}'],
  ['trace-direction-zero', '/v1/trace', '{"direction": [0, 0, 0]}'],
  ['trace-direction-type', '/v1/trace', '{"direction": [1, "a", 0]}'],
  ['trace-methods-empty', '/v1/trace', '{"pixel": [1, 2], "methods": []}'],
  ['trace-methods-unknown', '/v1/trace', '{"pixel": [1, 2], "methods": ["rk4", "nope"]}'],
  ['trace-methods-type', '/v1/trace', '{"pixel": [1, 2], "methods": [5]}'],
  ['trace-methods-frame', '/v1/trace', '{"pixel": [1, 2], "methods": ["rk4", "yoshida6-grouped"], "integrator": {"frame": "global"}}'],
  ['trace-states-over-limit', '/v1/trace', '{"pixel": [1, 2], "states": 101}'],
  ['trace-states-direction', '/v1/trace', '{"direction": [1, 0, 0], "states": 5}'],
  ['trace-scene-range', '/v1/trace', '{"pixel": [1, 2], "camera": {"fov": 500}}'],
  ['trace-steps-over-limit', '/v1/trace', '{"pixel": [1, 2], "integrator": {"max_steps": 2000000}}'],
];

// What a problem answer is, for the golden file (its instance and title are not:
// the title is fixed per type, the instance is the path asked).
const PROBLEM_KEYS = ['status', 'type', 'field', 'pointer', 'detail', 'allowed', 'minimum', 'maximum',
  'exclusive_minimum', 'allowed_values', 'max_length', 'nullable', 'limit', 'accept', 'retry_after'];
async function answerOf(res) {
  const text = await res.text();
  if (res.status === 200) return { status: 200 };
  const body = JSON.parse(text);
  const out = {};
  for (const k of PROBLEM_KEYS) if (body[k] !== undefined) out[k] = body[k];
  return out;
}

function setBody(pathName, value) {
  const root = {};
  const parts = pathName.split('.');
  let o = root;
  for (const p of parts.slice(0, -1)) o = o[p] = {};
  o[parts.at(-1)] = value;
  return root;
}

function cliAnswer(args) {
  const r = spawnSync(SYMRAY, ['render', '-q', '-o', '/dev/null', ...args], { encoding: 'utf8' });
  return { exit: r.status, stderr: r.stderr.trim() };
}

// query "a=1&b=2" -> ['--set', 'a=1', '--set', 'b=2'] (decoded)
function setArgs(query) {
  return query.split('&').flatMap(kv => ['--set', decodeURIComponent(kv)]);
}

// ------------------------------------------------------------ errors

describe('error answers match tests/golden/errors.json', () => {
  test('every field out of range or of the wrong type, every rule, limit and bad body', async () => {
    const golden = load('errors.json');
    const got = {};
    for (const [name, schema] of paramsByPath) {
      for (const [label, text, json] of badValues(schema)) {
        const id = `${name} ${label}`;
        if (text !== null) {
          got[`${id} GET`] = await answerOf(await fetch(`${d.url}/v1/render.png?${name}=${encodeURIComponent(text)}`));
          got[`${id} CLI`] = cliAnswer(['--set', `${name}=${text}`]);
        }
        got[`${id} POST`] = await answerOf(await postJson(`${d.url}/v1/render`, setBody(name, json)));
      }
    }
    for (const [label, query] of RULES) {
      got[`rule ${label} GET`] = await answerOf(await fetch(`${d.url}/v1/render.png?${query}`));
      if (!label.startsWith('repeated') && !label.includes('server-limit') && !label.startsWith('cost') &&
          !label.includes('without-value'))
        got[`rule ${label} CLI`] = cliAnswer(setArgs(query));
    }
    for (const [label, route, body] of BODIES)
      got[`body ${label}`] = await answerOf(await postJson(d.url + route, body));
    if (WRITE) { save('errors.json', got); return; }
    const missing = Object.keys(got).filter(k => !(k in golden));
    assert.deepEqual(missing, [], 'cases not in tests/golden/errors.json (GOLDEN_WRITE=1 adds them)');
    for (const k of Object.keys(golden)) assert.deepEqual(got[k], golden[k], k);
  });
});

// ------------------------------------------------------------ pixels

// Small scenes covering every sky, output, mode, frame and method family.
const SCENES = [
  ['default', ''],
  ['four-color', 'sky.kind=four-color'],
  ['grid', 'sky.kind=grid&camera.fov=90'],
  ['bsc', 'sky.kind=bsc&camera.fov=120'],
  ['close', 'observer.r=3&camera.fov=120&sky.kind=four-color'],
  ['inside-photon-sphere', 'observer.r=1.3&camera.fov=150&sky.kind=grid'],
  ['inclined', 'observer.theta=30&observer.phi=40&camera.forward=-1,0.3,0.2&camera.up=0,0,1&sky.kind=grid'],
  ['finite-sky', 'sky.radius=60&sky.kind=four-color'],
  ['no-hole', 'rg=0&sky.kind=grid'],
  ['scaled', 'rg=0.5&observer.r=10&sky.kind=four-color'],
  ['narrow', 'camera.fov=8&camera.forward=-1,0.1,0&sky.kind=grid'],
  ['samples', 'camera.samples=2&sky.kind=four-color'],
  ['order', 'output=order&camera.fov=30'],
  ['direct', 'mode=direct&sky.kind=four-color&camera.width=48&camera.height=27'],
  ['direct-rk4', 'mode=direct&integrator.method=rk4&integrator.tau=0.02&sky.kind=four-color&camera.width=32&camera.height=18'],
  ['direct-dopri5', 'mode=direct&integrator.method=dopri5&sky.kind=grid&camera.width=32&camera.height=18'],
  ['table-kahanli8', 'integrator.method=kahanli8-grouped&integrator.tau=0.2&sky.kind=four-color'],
  ['table-s4-fixed', 'integrator.method=s4&integrator.step=fixed&integrator.tau=0.05&sky.kind=grid'],
  ['global-gl4', 'integrator.method=gl4&integrator.frame=global&sky.kind=four-color&camera.width=32&camera.height=18'],
  ['exact', 'integrator.method=exact&sky.kind=grid'],
  ['steps', 'output=steps&camera.width=48&camera.height=27'],
  ['hamiltonian', 'output=hamiltonian&camera.width=48&camera.height=27'],
  ['error', 'output=error&camera.width=48&camera.height=27'],
  ['status', 'output=status&camera.width=48&camera.height=27'],
  ['crop', 'camera.width=200&camera.height=120&crop.x=50&crop.y=30&crop.width=64&crop.height=40&sky.kind=four-color'],
  ['disk', 'disk.kind=thin&observer.r=30&observer.theta=80&camera.fov=70'],
  ['disk-checker-direct', 'disk.kind=thin&disk.emission=checker&mode=direct&observer.r=30&observer.theta=80&camera.fov=70&camera.width=48&camera.height=27'],
  ['disk-transparent', 'disk.kind=thin&disk.opacity=transparent&observer.r=20&observer.theta=60&camera.fov=80&sky.kind=grid'],
  ['disk-uniform', 'disk.kind=thin&disk.emission=uniform&disk.temperature=6000&camera.exposure=-1&observer.theta=88'],
  ['disk-redshift', 'disk.kind=thin&output=redshift&observer.r=30&observer.theta=80&camera.fov=70'],
  ['disk-order', 'disk.kind=thin&output=order&observer.r=6&observer.theta=45&camera.fov=120'],
  ['orbit-grid', 'observer.motion=orbit&observer.r=6&camera.fov=100&sky.kind=grid'],
  ['infall-direct', 'observer.motion=infall&observer.r=3&camera.fov=120&sky.kind=four-color&mode=direct&camera.width=48&camera.height=27'],
  ['uniform', 'sky.kind=uniform&observer.r=4&camera.fov=120&camera.exposure=-2'],
  ['uniform-velocity', 'sky.kind=uniform&observer.motion=velocity&observer.velocity=0,0.6,0.3&camera.fov=120&camera.exposure=-2'],
  ['disk-orbit', 'disk.kind=thin&observer.motion=orbit&observer.r=30&observer.theta=80&camera.fov=70'],
];
const SIZE = 'camera.width=96&camera.height=54';

function sha(rgb) { return createHash('sha256').update(rgb).digest('hex'); }

describe('pixels match tests/golden/pixels.json', () => {
  test('every scene of the list renders the same decoded pixels (CLI, and over HTTP for some)', async () => {
    const golden = load('pixels.json');
    const got = {};
    for (const [name, q] of SCENES) {
      const query = q.includes('camera.width') ? q : [SIZE, q].filter(Boolean).join('&');
      const r = spawnSync(SYMRAY, ['render', '-q', '-o', '-', ...setArgs(query)], { maxBuffer: 1 << 26 });
      assert.equal(r.status, 0, `${name}: ${r.stderr}`);
      const img = decodePngRgb(r.stdout);
      got[name] = `${img.width}x${img.height} ${sha(img.rgb)}`;
      if (['default', 'four-color', 'order', 'crop', 'disk'].includes(name)) {
        const res = await fetch(`${d.url}/v1/render.png?${query}`);
        assert.equal(res.status, 200, name);
        const h = decodePngRgb(Buffer.from(await res.arrayBuffer()));
        assert.equal(`${h.width}x${h.height} ${sha(h.rgb)}`, got[name], `${name}: HTTP and CLI disagree`);
      }
    }
    // a ladder rung (its own framing code)
    const tmp = spawnSync('mktemp', ['-d'], { encoding: 'utf8' }).stdout.trim();
    const lr = spawnSync(SYMRAY, ['ladder', '-q', '-o', tmp, '--rungs', '3', '--set', 'camera.width=64', '--set',
      'camera.height=36', '--set', 'sky.kind=four-color'], { encoding: 'utf8' });
    assert.equal(lr.status, 0, lr.stderr);
    for (const k of [0, 1, 2]) {
      const file = readFileSync(path.join(tmp, `rung-${k}.png`));
      const img = decodePngRgb(file);
      got[`ladder-rung-${k}`] = `${img.width}x${img.height} ${sha(img.rgb)}`;
    }
    spawnSync('rm', ['-rf', tmp]);
    if (WRITE) { save('pixels.json', got); return; }
    assert.deepEqual(Object.keys(got).filter(k => !(k in golden)), [], 'scenes not in tests/golden/pixels.json');
    for (const k of Object.keys(golden)) assert.equal(got[k], golden[k], k);
  });
});
