// framing.test.mjs — the HTTP layer's own defences, each request sent raw
// (so no client library tidies the bytes): conflicting or malformed framing
// (two Content-Lengths, Transfer-Encoding other than chunked, both at once)
// is one 400 and a close, and nothing after it is read as a request; NUL and
// control bytes in the target are a 400 before routing; what cannot be
// HTTP/1.1 (a NUL, a TLS ClientHello, an SSH banner) gets a prompt answer;
// the access log escapes what it writes; a half-close counts as hanging up;
// one Host only, and absolute-form targets are routed by their path; one IP
// is capped in connections while another is served, a head must be whole
// within --head-timeout however it trickles, and behind a --trusted-proxy
// the client is the one X-Forwarded-For names. A second client is
// 127.0.0.2 (every 127/8 address is loopback).
import assert from 'node:assert/strict';
import net from 'node:net';
import { after, before, describe, test } from 'node:test';

import { PROBLEM_PREFIX, exchange, getJson, makePng, metric, sceneHasMode, slowQuery, startDaemon, waitFor } from './helpers.mjs';

const OTHER = '127.0.0.2';

// Every status line in a reply (a well-formed reply has exactly one).
const statusLines = reply => reply.toString('latin1').match(/HTTP\/1\.[01] \d{3} /g) || [];

// The one response in a reply: status, headers (lower-case names), body.
function response(reply) {
  const text = reply.toString('latin1');
  const end = text.indexOf('\r\n\r\n');
  const m = /^HTTP\/1\.1 (\d{3}) /.exec(text);
  if (!m || end < 0) return { status: null, headers: {}, body: '' };
  const headers = {};
  for (const line of text.slice(0, end).split('\r\n').slice(1)) {
    const i = line.indexOf(':');
    headers[line.slice(0, i).toLowerCase()] = line.slice(i + 1).trim();
  }
  return { status: Number(m[1]), headers, body: reply.subarray(end + 4).toString('utf8') };
}

// Asserts one well-formed problem reply with this status (and field): a
// single status line, a body as long as its Content-Length, valid JSON.
function expectOneProblem(reply, status, field) {
  const lines = statusLines(reply);
  assert.equal(lines.length, 1, `one status line, got ${lines.length}: ${reply.toString('latin1').slice(0, 300)}`);
  const r = response(reply);
  assert.equal(r.status, status, reply.toString('latin1').slice(0, 300));
  assert.match(r.headers['content-type'] || '', /^application\/problem\+json/);
  assert.equal(r.headers.connection, 'close');
  assert.equal(Buffer.byteLength(r.body), Number(r.headers['content-length']));
  const body = JSON.parse(r.body);
  assert.equal(body.status, status);
  assert.ok(body.type.startsWith(PROBLEM_PREFIX), body.type);
  if (field !== undefined) assert.equal(body.field, field, r.body);
  return body;
}

const raw = text => Buffer.from(text, 'latin1');
const post = (headers, body) => raw(`POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n${headers}\r\n${body}`);

// A TLS 1.2 ClientHello as a browser opens https:// with (SNI "localhost"): no CRLF anywhere.
const CLIENT_HELLO = Buffer.from(
  '16030100a5010000a10303' + '11'.repeat(32) + '00' + '0020' + 'c02bc02fc02cc030cca9cca8c013c014009c009d002f0035000a' +
  '0100' + '0058' + '0000000e000c0000096c6f63616c686f7374' + '000b000403000102' + '000a000a0008001d001700180019' +
  '000d0018001604030503060308040805080604010501060102030201' + '0023000000170000ff01000100', 'hex');

describe('framing and the request head', () => {
  let d, hasMode;
  before(async () => {
    d = await startDaemon([]);
    hasMode = await sceneHasMode(d.url);
  });
  after(async () => { assert.equal((await d.stop()).code, 0, d.stderr()); });

  test('#10 two Content-Lengths: one 400, the connection closed, the rest of the body never read as a request', async () => {
    const body = '{"camera":{"width":8,"height":8}}'; // 33 bytes
    const r = await exchange(d.url, Buffer.concat([
      post('Content-Length: 5\r\nContent-Length: 33\r\n', body),
      raw('GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n')]));
    assert.ok(r.closed, 'closed by the server');
    expectOneProblem(r.reply, 400, 'Content-Length');
  });

  test('#10 Transfer-Encoding other than chunked, with Content-Length, twice or in HTTP/1.0: 400 and close', async () => {
    const chunks = '2\r\n{}\r\n0\r\n\r\n';
    const cases = [ // headers, body, the header the problem names (the one that made it ambiguous)
      ['Transfer-Encoding: identity\r\nContent-Length: 2\r\n', '{}', 'Transfer-Encoding'],
      ['Transfer-Encoding: gzip, chunked\r\n', chunks, 'Transfer-Encoding'],
      ['Transfer-Encoding: chunked\r\nContent-Length: 2\r\n', chunks, 'Content-Length'],
      ['Content-Length: 2\r\nTransfer-Encoding: chunked\r\n', chunks, 'Transfer-Encoding'],
      ['Transfer-Encoding: chunked\r\nTransfer-Encoding: chunked\r\n', chunks, 'Transfer-Encoding'],
    ];
    for (const [headers, body, field] of cases) {
      const r = await exchange(d.url, post(headers, body), { waitMs: 3000 });
      assert.ok(r.closed, `closed after ${JSON.stringify(headers)}`);
      expectOneProblem(r.reply, 400, field);
    }
    const old = await exchange(d.url, raw('POST /v1/render HTTP/1.0\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n2\r\n{}\r\n0\r\n\r\n'));
    expectOneProblem(old.reply, 400, 'Transfer-Encoding');
    // chunked alone is fine
    const ok = await exchange(d.url, post('Transfer-Encoding: chunked\r\n', '2\r\n{}\r\n0\r\n\r\n'));
    assert.equal(response(ok.reply).status, 200);
  });

  test('#10 a second request on the same connection is never read: one reply, Connection: close', async () => {
    const r = await exchange(d.url, raw('GET /healthz HTTP/1.1\r\nHost: x\r\n\r\nDELETE /v1/skies/x HTTP/1.1\r\nHost: x\r\n\r\n'));
    assert.equal(statusLines(r.reply).length, 1, r.reply.toString('latin1'));
    assert.equal(response(r.reply).status, 200);
    assert.equal(response(r.reply).headers.connection, 'close');
    assert.ok(r.closed);
  });

  test('#11 a raw NUL or control byte in the target: 400 before routing, nothing stored', async () => {
    const sky = makePng(16, 8, () => [1, 2, 3]);
    const targets = ['/index.html\0.png', '/v1/render.png?camera.width=8\0&observer.r=0.5', '/\x01', '/a\x7fb', '/a\tb',
      '/v1/render.png?camera.fov=30\x1b[31m', '/caf\xe9'];
    for (const t of targets) {
      const r = await exchange(d.url, raw(`GET ${t} HTTP/1.1\r\nHost: x\r\n\r\n`));
      expectOneProblem(r.reply, 400, 'request-target');
    }
    const put = await exchange(d.url, Buffer.concat([
      raw(`PUT /v1/skies/rawnul\0evil HTTP/1.1\r\nHost: x\r\nContent-Type: image/png\r\nContent-Length: ${sky.length}\r\n\r\n`), sky]));
    expectOneProblem(put.reply, 400, 'request-target');
    const { body } = await getJson(d.url + '/v1/skies');
    assert.ok(!JSON.stringify(body).includes('rawnul'), JSON.stringify(body));
  });

  test('#12 the access log escapes control bytes in every field', async () => {
    const forged = '/x%0Asymray:%20127.0.0.1%20DELETE%20/v1/skies/op-sky%20204%200%20B%200.1%20ms%1b[31m';
    const r = await exchange(d.url, raw(`GET ${forged} HTTP/1.1\r\nHost: x\r\n\r\n`));
    assert.equal(response(r.reply).status, 404);
    await exchange(d.url, raw('GET /nul\0here HTTP/1.1\r\nHost: x\r\n\r\n')); // refused by the gate, logged too
    await waitFor('both log lines', () => d.stderr().includes('/x\\x0asymray:') && d.stderr().includes('/nul\\x00'));
    const log = d.stderr();
    assert.ok(!/^symray: 127\.0\.0\.1 DELETE \/v1\/skies\/op-sky/m.test(log), 'a forged log line');
    assert.ok(!log.includes('\x1b'), 'a terminal escape reached the log');
    assert.ok(!log.includes('\0'), 'a NUL reached the log');
    assert.match(log, /GET \/x\\x0asymray:\\x20127\.0\.0\.1\\x20DELETE.*\\x1b\[31m 404 /);
    for (const line of log.split('\n')) assert.ok(/^[\x20-\x7e]*$/.test(line), `not plain ASCII: ${JSON.stringify(line)}`);
  });

  test('#13 what cannot be HTTP/1.1 gets a prompt answer, not a wait for the timeout', async () => {
    const cases = [
      [raw('\0\r\n\r\n'), 400],
      [CLIENT_HELLO, 400],
      [raw('SSH-2.0-OpenSSH_9.2p1 Debian-2\r\n'), 400],
      [post('Transfer-Encoding: identity\r\nContent-Length: 2\r\n', '{}'), 400],
      [raw('GET /healthz HTTP/1.1\nHost: x\n\n'), 400],
      [raw('GET /healthz HTTP/1.1\r\nHost: x\r\n folded\r\n\r\n'), 400],
      [raw('GET /healthz HTTP/1.1\r\nHost : x\r\n\r\n'), 400],
      [raw('PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n'), 505],
      [raw('GET /healthz HTTP/3.0\r\nHost: x\r\n\r\n'), 505],
    ];
    for (const [bytes, status] of cases) {
      const r = await exchange(d.url, bytes, { waitMs: 4000 });
      assert.ok(r.closed && r.ms < 1000, `${JSON.stringify(bytes.toString('latin1').slice(0, 30))}: closed ${r.closed} after ${r.ms.toFixed(0)} ms`);
      expectOneProblem(r.reply, status);
    }
  });

  test('#14 a malformed Content-Length gets one well-formed 400, not two header blocks', async () => {
    for (const value of ['-1', '+33', '0x21', '33, 33', '99999999999999999999', '', '3 3', '1e2']) {
      const r = await exchange(d.url, post(`Content-Length: ${value}\r\n`, '{}'));
      expectOneProblem(r.reply, 400, 'Content-Length');
      assert.ok(r.closed, `closed after Content-Length: ${value}`);
    }
  });

  test('#15 a half-close counts as hanging up: the render is cancelled, its slot freed, the log says so', async () => {
    const before = (await metric(d.url, 'symray_rejections_total{reason="client_gone"}')) || 0;
    const r = await exchange(d.url, raw(`GET /v1/render.png?${slowQuery(hasMode, 320, 180, '&camera.fov=41')} HTTP/1.1\r\nHost: x\r\n\r\n`),
      { halfClose: true, waitMs: 10000 });
    assert.ok(r.closed, 'the server closed the connection');
    assert.equal(r.reply.length, 0, 'nothing is sent to a client that hung up');
    await waitFor('the slot freed', async () => (await getJson(d.url + '/healthz')).body.renders_in_progress === 0, 3000);
    await waitFor('the cancellation counted', async () => (await metric(d.url, 'symray_rejections_total{reason="client_gone"}')) === before + 1, 3000);
    await waitFor('the log line', () => /GET \/v1\/render\.png - \(the client hung up before the reply; a half-close counts\)/.test(d.stderr()));
    // a request that needs no render slot is still answered after a half-close
    const h = await exchange(d.url, raw('GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n'), { halfClose: true });
    assert.equal(response(h.reply).status, 200);
  });

  test('#16 two Host headers or an invalid one: 400; an absolute-form target is routed by its path', async () => {
    for (const hosts of ['Host: x\r\nHost: y\r\n', 'Host: a b\r\n', 'Host: x/y\r\n', 'Host: u@x\r\n']) {
      const r = await exchange(d.url, raw(`GET /healthz HTTP/1.1\r\n${hosts}\r\n`));
      expectOneProblem(r.reply, 400, 'Host');
    }
    const health = response((await exchange(d.url, raw('GET http://x/healthz HTTP/1.1\r\nHost: x\r\n\r\n'))).reply);
    assert.equal(health.status, 200);
    assert.equal(JSON.parse(health.body).status, 'ok');
    const png = response((await exchange(d.url, raw('GET HTTP://x:8080/v1/render.png?camera.width=8&camera.height=8&integrator.method=exact HTTP/1.1\r\nHost: y\r\n\r\n'))).reply);
    assert.equal(png.status, 200);
    assert.equal(png.headers['content-type'], 'image/png');
    const page = response((await exchange(d.url, raw('GET http://x HTTP/1.1\r\nHost: x\r\n\r\n'))).reply);
    assert.equal(page.status, 200);
    assert.match(page.headers['content-type'], /^text\/html/);
    for (const t of ['http://u@x/healthz', 'http://x%2fv1/healthz', 'http:///healthz', 'x:443', 'healthz']) {
      const r = await exchange(d.url, raw(`GET ${t} HTTP/1.1\r\nHost: x\r\n\r\n`));
      expectOneProblem(r.reply, 400, 'request-target');
    }
  });

  test('the largest head the gate passes is one libmicrohttpd takes; past it, the gate answers 431 or 414', async () => {
    const budget = 65536 / 4 * 3; // --connection-memory 65536
    const head = extra => `GET /healthz HTTP/1.1\r\nHost: x\r\n${extra}\r\n`;
    const fixed = head('X-Big: \r\n').length + 80 * 2; // two header lines
    const big = n => raw(head(`X-Big: ${'a'.repeat(n)}\r\n`));
    assert.equal(response((await exchange(d.url, big(budget - fixed))).reply).status, 200);
    expectOneProblem((await exchange(d.url, big(budget - fixed + 1))).reply, 431);
    const many = n => raw(head(Array.from({ length: n }, (_, i) => `X-${i}: v\r\n`).join('')));
    assert.equal(response((await exchange(d.url, many(450))).reply).status, 200);
    expectOneProblem((await exchange(d.url, many(600))).reply, 431);
    const line = n => raw(`GET /healthz?${'a'.repeat(n)} HTTP/1.1\r\nHost: x\r\n\r\n`);
    assert.equal(response((await exchange(d.url, line(budget - 200))).reply).status, 200);
    expectOneProblem((await exchange(d.url, line(budget + 10))).reply, 414);
  });
});

// Opens a connection from localAddress that sends part of a head and waits.
function holdOpen(url, localAddress, bytes = 'GET /healthz HTTP/1.1\r\nHost: x\r\n') {
  const { port } = new URL(url);
  return new Promise((resolve, reject) => {
    const sock = net.connect({ port: Number(port), host: '127.0.0.1', localAddress });
    sock.on('error', reject);
    sock.on('connect', () => { sock.write(bytes); resolve(sock); });
  });
}

describe('connections per client and the head deadline', () => {
  test('#4 one IP at --connections-per-ip (16 by default) gets 429; another IP is served at once', async () => {
    const d = await startDaemon([]);
    const held = [];
    try {
      for (let k = 0; k < 16; k++) held.push(await holdOpen(d.url, OTHER));
      const over = await exchange(d.url, raw('GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n'), { localAddress: OTHER });
      const body = expectOneProblem(over.reply, 429);
      assert.equal(body.limit.name, 'connections-per-ip');
      assert.equal(body.limit.value, 16);
      const t0 = performance.now();
      const r = await exchange(d.url, raw('GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n'));
      assert.equal(response(r.reply).status, 200);
      assert.ok(performance.now() - t0 < 500, `healthz from another IP took ${(performance.now() - t0).toFixed(0)} ms`);
      assert.equal(await metric(d.url, 'symray_rejections_total{reason="connections"}'), 1);
      // a place frees when a connection ends
      held.pop().destroy();
      await waitFor('a place for 127.0.0.2', async () =>
        response((await exchange(d.url, raw('GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n'), { localAddress: OTHER })).reply).status === 200, 3000);
    } finally {
      for (const s of held) s.destroy();
      assert.equal((await d.stop()).code, 0, d.stderr());
    }
  });

  test('#4 a head must be whole within --head-timeout, however it trickles (a line every 300 ms)', async () => {
    const d = await startDaemon(['--head-timeout', '1', '--connection-timeout', '5']);
    try {
      const sock = await holdOpen(d.url, undefined);
      const t0 = performance.now();
      const timer = setInterval(() => { if (!sock.destroyed) sock.write('X-a: b\r\n'); }, 300);
      const { closedMs, got } = await new Promise(resolve => {
        let got = '';
        sock.on('data', c => { got += c; });
        const end = () => resolve({ closedMs: performance.now() - t0, got });
        sock.on('close', end);
        sock.on('error', end);
        setTimeout(() => { sock.destroy(); end(); }, 6000);
      });
      clearInterval(timer);
      assert.equal(got, '', 'no reply to a head that never ended');
      assert.ok(closedMs > 800 && closedMs < 2500, `closed after ${closedMs.toFixed(0)} ms (head timeout 1 s)`);
      assert.equal(await metric(d.url, 'symray_rejections_total{reason="head_timeout"}'), 1);
      assert.match(d.stderr(), /gate: closed, no whole request head within --head-timeout 1 s/);
    } finally {
      assert.equal((await d.stop()).code, 0, d.stderr());
    }
  });
});

describe('behind a trusted proxy', () => {
  let d, hasMode;
  before(async () => {
    d = await startDaemon(['--trusted-proxy', '127.0.0.1/32', '--connections-per-ip', '4', '--renders-per-client', '1']);
    hasMode = await sceneHasMode(d.url);
  });
  after(async () => { assert.equal((await d.stop()).code, 0, d.stderr()); });

  // (Connection: close: a trusted proxy's connection would otherwise stay open for its next request)
  const get = (path, xff) => raw(`GET ${path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n${xff ? `X-Forwarded-For: ${xff}\r\n` : ''}\r\n`);

  test('#4 the client is the X-Forwarded-For address nearest the proxy that is not itself trusted', async () => {
    await exchange(d.url, get('/healthz?one', '198.51.100.1, 203.0.113.7'));
    await exchange(d.url, get('/healthz?two', '203.0.113.8, 127.0.0.1'));
    await exchange(d.url, get('/healthz?three', 'garbage'));
    await exchange(d.url, get('/healthz?four', '203.0.113.9'), { localAddress: OTHER }); // not a trusted peer: ignored
    await waitFor('four log lines', () => (d.stderr().match(/GET \/healthz 200/g) || []).length >= 4);
    const lines = d.stderr().split('\n').filter(l => l.includes('GET /healthz 200'));
    assert.deepEqual(lines.map(l => l.split(' ')[1]), ['203.0.113.7', '203.0.113.8', '127.0.0.1', OTHER]);
  });

  test('#4 per-client render caps count the forwarded client, not the proxy', async () => {
    const slow = get(`/v1/render.png?${slowQuery(hasMode, 320, 180, '&camera.fov=47')}`, '203.0.113.7');
    const { port } = new URL(d.url);
    const first = net.connect(Number(port), '127.0.0.1', () => first.write(slow));
    first.on('error', () => {});
    try {
      await waitFor('a render in progress', async () => (await metric(d.url, 'symray_renders_in_progress')) === 1, 5000, 20);
      const same = await exchange(d.url, get(`/v1/render.png?${slowQuery(hasMode, 32, 18, '&camera.fov=48')}`, '203.0.113.7'));
      assert.equal(response(same.reply).status, 429, same.reply.toString('latin1').slice(0, 200));
      // another forwarded client is admitted (it waits for the one slot, so it has no answer yet)
      const other = await exchange(d.url, get(`/v1/render.png?${slowQuery(hasMode, 32, 18, '&camera.fov=49')}`, '203.0.113.8'), { waitMs: 500 });
      assert.notEqual(response(other.reply).status, 429);
    } finally {
      first.destroy();
    }
  });

  test('#4 a trusted proxy is not capped per IP and may reuse its connection', async () => {
    const held = [];
    try {
      for (let k = 0; k < 6; k++) held.push(await holdOpen(d.url, undefined)); // past --connections-per-ip 4
      const r = await exchange(d.url, raw('GET /healthz HTTP/1.1\r\nHost: x\r\n\r\nGET /readyz HTTP/1.1\r\nHost: x\r\n\r\n'), { waitMs: 1500 });
      assert.equal(statusLines(r.reply).length, 2, r.reply.toString('latin1'));
      assert.notEqual(response(r.reply).headers.connection, 'close');
      const capped = [];
      for (let k = 0; k < 4; k++) capped.push(await holdOpen(d.url, OTHER));
      const over = await exchange(d.url, raw('GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n'), { localAddress: OTHER });
      expectOneProblem(over.reply, 429);
      held.push(...capped);
    } finally {
      for (const s of held) s.destroy();
    }
  });
});
