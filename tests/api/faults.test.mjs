// faults.test.mjs — the sky store under SIGKILL: killed mid-body, right after
// the last byte (while the daemon checks and writes it) or with a partial
// temporary file left behind, a restart finds the old sky or none, never a
// partial file, lists and serves no temporary file, and renders the stored
// skies as before. (SIGTERM draining an in-flight render is load.test.mjs;
// a clean SIGTERM restart and a client hanging up mid-upload are skies.test.mjs.)
import assert from 'node:assert/strict';
import { randomBytes } from 'node:crypto';
import { readdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import net from 'node:net';
import path from 'node:path';
import { describe, test } from 'node:test';

import { ADMIN, ADMIN_TOKEN, getJson, makePng, pngSize, startDaemon, tempDir } from './helpers.mjs';

const put = (url, name, body) =>
  fetch(`${url}/v1/skies/${name}`, { method: 'PUT', headers: { 'Content-Type': 'image/png', ...ADMIN }, body });

// Opens a raw PUT of `body`, sends `fraction` of it, and resolves once that much is written.
function startUpload(url, name, body, fraction) {
  const { port } = new URL(url);
  const sock = net.connect(Number(port), '127.0.0.1');
  sock.on('error', () => {});
  const n = Math.floor(body.length * fraction);
  return new Promise(resolve => sock.on('connect', () => {
    sock.write(`PUT /v1/skies/${name} HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer ${ADMIN_TOKEN}\r\nContent-Type: image/png\r\nContent-Length: ${body.length}\r\n\r\n`);
    sock.write(body.subarray(0, n), () => resolve(sock));
  }));
}

// The sky directory must hold only NAME.png files, each a whole PNG equal to one of `allowed[name]`.
// allowTmp: a kill during write_file may leave a .tmp-* file (never listed
// or served, removed at the next start); anything else must be a whole sky.
function checkStore(dataDir, allowed, { allowTmp = false } = {}) {
  const files = readdirSync(path.join(dataDir, 'skies')).filter(f => !(allowTmp && f.startsWith('.tmp-')));
  for (const f of files) {
    if (f.endsWith('.owner')) { /* who stored a sky: a label line */
      assert.match(readFileSync(path.join(dataDir, 'skies', f), 'latin1'), /^[A-Za-z0-9_-]*\n$/, f);
      continue;
    }
    assert.match(f, /^[A-Za-z0-9][A-Za-z0-9_-]*\.png$/, `unexpected file in the sky store: ${f}`);
    const bytes = readFileSync(path.join(dataDir, 'skies', f));
    pngSize(bytes); // a PNG signature and header
    assert.equal(bytes.subarray(-8, -4).toString('latin1'), 'IEND', `${f} is cut short`);
    const options = allowed[f.slice(0, -4)] || [];
    assert.ok(options.some(b => b.equals(bytes)), `${f} (${bytes.length} B) is neither the old nor the new sky`);
  }
  return files;
}

async function listed(url) {
  const { body } = await getJson(url + '/v1/skies');
  return body.stored.map(s => s.name).sort();
}

// kill -9 this long after the last byte: early ones land in the decode, late ones after the rename
const DELAYS = [0, 10, 40, 120, 300, 1000];
const noisy = (w, h) => { const r = randomBytes(w * h * 3); return makePng(w, h, (x, y) => { const i = (y * w + x) * 3; return [r[i], r[i + 1], r[i + 2]]; }); };

describe('SIGKILL and the sky store', () => {
  const dataDir = tempDir('symray-faults-');
  const oldSky = makePng(64, 32, (x, y) => [x * 4, y * 8, 90]);
  const newSky = noisy(1024, 512); // ~1.5 MB: receiving and writing it takes a moment
  const renderSky = url => fetch(`${url}/v1/render.png?camera.width=48&camera.height=27&integrator.method=exact&sky.kind=image&sky.image=keep`);

  test('killed mid-body, right after the body, or with a stale temporary file: old sky or none, never a partial one', async () => {
    let d = await startDaemon([], { dataDir, keepDataDir: true });
    try {
      assert.equal((await put(d.url, 'keep', oldSky)).status, 201);
      const before = Buffer.from(await (await renderSky(d.url)).arrayBuffer());
      const outcomes = [];
      // 1. half the body of a replacement and of a new sky, then kill -9
      for (const name of ['keep', 'fresh']) {
        await startUpload(d.url, name, newSky, 0.5);
        await new Promise(r => setTimeout(r, 100));
        assert.equal((await d.stop('SIGKILL')).signal, 'SIGKILL');
        checkStore(dataDir, { keep: [oldSky] });
        d = await startDaemon([], { dataDir, keepDataDir: true });
        assert.deepEqual(await listed(d.url), ['keep']);
        outcomes.push(`half body of ${name}: store unchanged`);
      }
      // 2. the whole body, then kill -9 after 0..1000 ms: the daemon is decoding,
      //    writing .tmp-* or renaming it; either sky may win, never a mix
      let sawNew = 0;
      for (const delay of DELAYS) {
        const sock = await startUpload(d.url, 'keep', newSky, 1);
        await new Promise(r => setTimeout(r, delay));
        await d.stop('SIGKILL');
        sock.destroy();
        checkStore(dataDir, { keep: [oldSky, newSky] }, { allowTmp: true });
        const now = readFileSync(path.join(dataDir, 'skies', 'keep.png'));
        sawNew += now.equals(newSky);
        d = await startDaemon([], { dataDir, keepDataDir: true });
        checkStore(dataDir, { keep: [oldSky, newSky] }); // a left .tmp-* is gone once it starts
        assert.deepEqual(await listed(d.url), ['keep']);
        const got = Buffer.from(await (await fetch(`${d.url}/v1/skies/keep`)).arrayBuffer());
        assert.ok(got.equals(now), 'GET serves the stored file');
        outcomes.push(`whole body, kill after ${delay} ms: ${now.equals(newSky) ? 'new' : 'old'} sky`);
        if (now.equals(newSky)) { // put the old one back for the next round
          assert.equal((await put(d.url, 'keep', oldSky)).status, 200);
        }
      }
      // 3. what a kill in the middle of write_file leaves: a partial .tmp-* file
      await d.stop('SIGKILL');
      const stale = path.join(dataDir, 'skies', `.tmp-keep-99999-0.png`);
      writeFileSync(stale, newSky.subarray(0, newSky.length >> 1));
      d = await startDaemon([], { dataDir, keepDataDir: true });
      assert.deepEqual(checkStore(dataDir, { keep: [oldSky] }).filter(f => !f.endsWith('.owner')), ['keep.png'],
        'the stale temporary file is removed at start');
      assert.deepEqual(await listed(d.url), ['keep']);
      assert.equal((await fetch(`${d.url}/v1/skies/.tmp-keep-99999-0`)).status, 404);
      outcomes.push('stale .tmp-* file: removed at start, never listed');
      // 4. after all that, the stored sky renders exactly as before
      const after = Buffer.from(await (await renderSky(d.url)).arrayBuffer());
      assert.ok(after.equals(before), 'a restarted daemon renders the stored sky to the same bytes');
      console.log(`faults: ${outcomes.join('; ')} (the new sky won ${sawNew} of ${DELAYS.length} kill-after-body races)`);
    } finally {
      await d.stop('SIGKILL');
      rmSync(dataDir, { recursive: true, force: true });
    }
  });
});
