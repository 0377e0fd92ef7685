// access.test.mjs — what an anonymous client may not do (hostile round 1,
// #1 and #2): store, replace or delete skies and read /metrics without a
// credential; fill the sky store with padded PNGs; pass the store's or a
// credential's quota. Anonymous clients come from 127.0.0.2, the operator
// from 127.0.0.1.
import assert from 'node:assert/strict';
import { writeFileSync } from 'node:fs';
import http from 'node:http';
import net from 'node:net';
import path from 'node:path';
import { after, before, describe, test } from 'node:test';
import zlib from 'node:zlib';

import { ADMIN, ADMIN_TOKEN, expectProblem, getJson, makePng, startDaemon, tempDir } from './helpers.mjs';

// fetch cannot bind a source address: node's http can.
function from(address, url, { method = 'GET', headers = {}, body } = {}) {
  return new Promise((resolve, reject) => {
    const req = http.request(url, { method, headers, localAddress: address }, res => {
      const chunks = [];
      res.on('data', c => chunks.push(c));
      res.on('end', () => resolve({ status: res.statusCode, headers: res.headers, body: Buffer.concat(chunks) }));
    });
    req.on('error', reject);
    req.end(body);
  });
}

const sky = (r, g, b) => makePng(64, 32, (x, y) => [(x * 4 + r) & 255, (y * 8 + g) & 255, b]);
const PNG = { 'Content-Type': 'image/png' };

let d;
before(async () => { d = await startDaemon([]); });
after(async () => { assert.equal((await d.stop()).code, 0); });

describe('writes need a credential', () => {
  test('an anonymous client can neither replace nor delete the operator\'s sky', async () => {
    const original = sky(0, 0, 200);
    assert.equal((await fetch(`${d.url}/v1/skies/op-sky`, { method: 'PUT', headers: { ...PNG, ...ADMIN }, body: original })).status, 201);
    const put = await from('127.0.0.2', `${d.url}/v1/skies/op-sky`, { method: 'PUT', headers: PNG, body: sky(9, 9, 9) });
    assert.equal(put.status, 401);
    assert.equal(put.headers['www-authenticate'], 'Bearer realm="symray"');
    const problem = JSON.parse(put.body);
    assert.equal(problem.type, 'urn:symray:problem:unauthorized');
    const del = await from('127.0.0.3', `${d.url}/v1/skies/op-sky`, { method: 'DELETE' });
    assert.equal(del.status, 401);
    const wrong = await from('127.0.0.2', `${d.url}/v1/skies/op-sky`,
      { method: 'DELETE', headers: { Authorization: 'Bearer ' + ADMIN_TOKEN.replace(/.$/, 'x') } });
    assert.equal(wrong.status, 401);
    assert.match(wrong.headers['www-authenticate'], /error="invalid_token"/);
    const got = await fetch(`${d.url}/v1/skies/op-sky`);
    assert.deepEqual(Buffer.from(await got.arrayBuffer()), original, 'the stored sky is the operator\'s');
  });

  test('the list says uploads are on, and /openapi.json documents the bearer scheme', async () => {
    const { body } = await getJson(`${d.url}/v1/skies`);
    assert.equal(body.uploads, true);
    const { body: doc } = await getJson(`${d.url}/openapi.json`);
    assert.deepEqual(doc.components.securitySchemes.bearer, { type: 'http', scheme: 'bearer',
      description: doc.components.securitySchemes.bearer.description });
    assert.deepEqual(doc.paths['/v1/skies/{name}'].put.security, [{ bearer: [] }]);
    assert.deepEqual(doc.paths['/v1/skies/{name}'].delete.security, [{ bearer: [] }]);
    assert.deepEqual(doc.paths['/metrics'].get.security, [{ bearer: [] }]);
    assert.equal(doc.paths['/v1/render.png'].get.security, undefined);
    assert.ok(doc.paths['/v1/skies/{name}'].put.responses['401']);
  });

  test('without a token file, uploads and /metrics are off (403); --metrics-public opens /metrics', async () => {
    const off = await startDaemon(['--admin-token-file', '']);
    try {
      await expectProblem(await fetch(`${off.url}/v1/skies/x`, { method: 'PUT', headers: PNG, body: sky(1, 1, 1) }),
        403, { type: 'forbidden' });
      await expectProblem(await fetch(`${off.url}/metrics`), 403, { type: 'forbidden' });
      const { body } = await getJson(`${off.url}/v1/skies`);
      assert.equal(body.uploads, false);
    } finally { assert.equal((await off.stop()).code, 0); }
    const open = await startDaemon(['--metrics-public', '1']);
    try {
      const res = await fetch(`${open.url}/metrics`);
      assert.equal(res.status, 200);
      assert.match(await res.text(), /^symray_build_info/m);
    } finally { assert.equal((await open.stop()).code, 0); }
  });

  test('a token file that breaks the rules stops the daemon from starting, naming the line', async () => {
    const dir = tempDir();
    const file = path.join(dir, 'tokens');
    writeFileSync(file, '# the operators\nshort\n');
    await assert.rejects(startDaemon(['--admin-token-file', file]), /tokens:2: a token must be 16 to 255 characters/);
  });
});

// A 1x1 RGB PNG with an ancillary "zzZz" chunk of n bytes before IDAT.
function padded(n) {
  const crcTable = Array.from({ length: 256 }, (_, k) => { let c = k; for (let i = 0; i < 8; i++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1; return c >>> 0; });
  const crc = buf => { let c = 0xffffffff; for (const b of buf) c = crcTable[(c ^ b) & 0xff] ^ (c >>> 8); return (c ^ 0xffffffff) >>> 0; };
  const chunk = (type, data) => {
    const len = Buffer.alloc(4); len.writeUInt32BE(data.length);
    const td = Buffer.concat([Buffer.from(type, 'latin1'), data]);
    const c = Buffer.alloc(4); c.writeUInt32BE(crc(td));
    return Buffer.concat([len, td, c]);
  };
  const ihdr = Buffer.alloc(13); ihdr.writeUInt32BE(1, 0); ihdr.writeUInt32BE(1, 4); ihdr[8] = 8; ihdr[9] = 2;
  return Buffer.concat([Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]), chunk('IHDR', ihdr),
    chunk('zzZz', Buffer.alloc(n, 0x61)), chunk('IDAT', zlib.deflateSync(Buffer.from([0, 1, 2, 3]))),
    chunk('IEND', Buffer.alloc(0))]);
}

describe('the sky store is bounded', () => {
  test('a 1x1 sky padded to 30 MB with an ancillary chunk is refused, quickly', async () => {
    const t0 = Date.now();
    const res = await fetch(`${d.url}/v1/skies/junk1`, { method: 'PUT', headers: { ...PNG, ...ADMIN }, body: padded(30 << 20) });
    const p = await expectProblem(res, 422, { type: 'invalid-png' });
    assert.match(p.detail, /ancillary chunks hold/);
    assert.ok(Date.now() - t0 < 5000);
    const { body } = await getJson(`${d.url}/v1/skies`);
    assert.ok(!body.stored.some(s => s.name === 'junk1'));
  });

  test('the store\'s total and each credential\'s quota are kept (507 naming the setting)', async () => {
    const dir = tempDir();
    const file = path.join(dir, 'tokens');
    writeFileSync(file, 'alice alice-token-0123456789abcdef\nbob bob-token-0123456789abcdef\n');
    const one = sky(0, 0, 0).length;
    const q = await startDaemon(['--admin-token-file', file, '--sky-store-bytes', String(5 * one + 100),
      '--sky-quota-bytes', String(2 * one + 50)]);
    const as = who => ({ ...PNG, Authorization: `Bearer ${who}-token-0123456789abcdef` });
    const put = (who, name, k) => fetch(`${q.url}/v1/skies/${name}`, { method: 'PUT', headers: as(who), body: sky(k, k, k) });
    try {
      assert.equal((await put('alice', 'a1', 1)).status, 201);
      assert.equal((await put('alice', 'a2', 2)).status, 201);
      const over = await expectProblem(await put('alice', 'a3', 3), 507, { type: 'storage-full' });
      assert.deepEqual(over.limit, { name: 'sky-quota-bytes', value: 2 * one + 50 });
      assert.equal((await put('alice', 'a2', 4)).status, 200, 'replacing her own sky stays within her quota');
      assert.equal((await put('bob', 'b1', 5)).status, 201, 'another credential has its own quota');
      assert.equal((await put('bob', 'b2', 6)).status, 201);
      const full = await expectProblem(await put('bob', 'b3', 7), 507, { type: 'storage-full' });
      assert.match(full.limit.name, /^sky-(store|quota)-bytes$/);
      const { body } = await getJson(`${q.url}/v1/skies`);
      assert.equal(body.store_bytes, [1, 4, 5, 6].reduce((n, k) => n + sky(k, k, k).length, 0));
      assert.equal(body.store_limit, 5 * one + 100);
    } finally { assert.equal((await q.stop()).code, 0); }
  });
});

describe('a slow upload holds no place for long', () => {
  test('a trickled upload gets 408 once it falls behind --body-min-rate, and the upload place is free again', async () => {
    const s = await startDaemon(['--body-grace', '1', '--body-min-rate', '1000', '--uploads', '1']);
    try {
      const { port } = new URL(s.url);
      const sock = net.connect(Number(port), '127.0.0.1');
      let reply = '';
      sock.on('data', c => { reply += c; });
      const closed = new Promise(r => sock.on('close', r));
      sock.on('error', () => {});
      await new Promise(r => sock.on('connect', r));
      sock.write(`PUT /v1/skies/hold HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer ${ADMIN_TOKEN}\r\n` +
        'Content-Type: image/png\r\nContent-Length: 33554432\r\n\r\n\x89PNG');
      const t0 = Date.now();
      const drip = setInterval(() => { if (!sock.destroyed) sock.write('x'); }, 400);
      await closed;
      clearInterval(drip);
      assert.match(reply, /^HTTP\/1\.1 408 /);
      assert.match(reply, /body-too-slow/);
      assert.ok(Date.now() - t0 < 5000, `408 after ${Date.now() - t0} ms`);
      const res = await fetch(`${s.url}/v1/skies/next`, { method: 'PUT', headers: { ...PNG, ...ADMIN }, body: sky(3, 3, 3) });
      assert.equal(res.status, 201, 'the only upload place is free');
    } finally { assert.equal((await s.stop()).code, 0); }
  });
});
