// hostile.test.mjs — a table of hostile requests, each sent raw on its own
// connection (so nothing normalises the path or the bytes): huge, negative
// and non-finite numbers, deep nesting, 10 MB bodies, truncated bodies, slow
// clients, invalid UTF-8, wrong methods on every route, path traversal and NUL
// bytes in sky names, static files and scene fields, PNG bombs as skies,
// oversized headers, repeated and unknown parameters, empty bodies and wrong
// content types. Each must get its exact status (and problem+json `field`
// where the request names one), /healthz must answer 200 after each, and the
// daemon's RSS must stay bounded over the whole table.
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import net from 'node:net';
import { after, before, describe, test } from 'node:test';
import zlib from 'node:zlib';

import { ADMIN, PROBLEM_PREFIX, makePng, startDaemon } from './helpers.mjs';

const RSS_BOUND_MB = 64;
const CONNECTION_TIMEOUT_S = 1; // the slow-client rows dribble slower than this

// ------------------------------------------------------------- raw HTTP

function request(method, path, { headers = {}, body, contentLength, chunked = false } = {}) {
  const lines = [`${method} ${path} HTTP/1.1`, 'Host: 127.0.0.1', 'Connection: close'];
  for (const [k, v] of Object.entries(headers)) lines.push(`${k}: ${v}`);
  const b = body === undefined ? undefined : Buffer.isBuffer(body) ? body : Buffer.from(body, 'latin1');
  if (chunked) {
    lines.push('Transfer-Encoding: chunked');
    const parts = [];
    for (let i = 0; i < b.length; i += 1 << 16) {
      const piece = b.subarray(i, i + (1 << 16));
      parts.push(Buffer.from(piece.length.toString(16) + '\r\n'), piece, Buffer.from('\r\n'));
    }
    parts.push(Buffer.from('0\r\n\r\n'));
    return Buffer.concat([Buffer.from(lines.join('\r\n') + '\r\n\r\n', 'latin1'), ...parts]);
  }
  if (contentLength !== undefined) lines.push(`Content-Length: ${contentLength}`);
  else if (b !== undefined) lines.push(`Content-Length: ${b.length}`);
  return Buffer.concat([Buffer.from(lines.join('\r\n') + '\r\n\r\n', 'latin1'), b || Buffer.alloc(0)]);
}

const json = (method, path, body, headers = {}) =>
  request(method, path, { headers: { 'Content-Type': 'application/json', ...headers }, body });
// Sky writes present the test credential, so the checks behind it are reached.
const png = (name, body, headers = {}, contentLength = undefined) =>
  request('PUT', `/v1/skies/${name}`, { headers: { 'Content-Type': 'image/png', ...ADMIN, ...headers }, body, contentLength });
const get = path => request('GET', path);

// Sends bytes (all at once, or in `dribble` pieces `everyMs` apart); resolves
// { reply, closedAfterMs } when the server closes, or after `closeAfterMs`.
function send(port, bytes, { dribble, everyMs = 0, closeAfterMs, timeoutMs = 20000 } = {}) {
  return new Promise((resolve, reject) => {
    const sock = net.connect(port, '127.0.0.1');
    const chunks = [];
    const t0 = Date.now();
    let done = false;
    const finish = () => {
      if (done) return;
      done = true;
      clearTimeout(guard);
      resolve({ reply: Buffer.concat(chunks), closedAfterMs: Date.now() - t0 });
    };
    const guard = setTimeout(() => { sock.destroy(); if (!done) { done = true; reject(new Error('no close within ' + timeoutMs + ' ms')); } }, timeoutMs);
    sock.on('data', d => chunks.push(d));
    sock.on('error', finish); // EPIPE / ECONNRESET after an early refusal: keep what came back
    sock.on('close', finish);
    sock.on('connect', async () => {
      if (dribble) {
        for (const piece of dribble) {
          if (sock.destroyed) break;
          sock.write(piece);
          await new Promise(r => setTimeout(r, everyMs));
        }
      } else {
        sock.write(bytes);
      }
      if (closeAfterMs !== undefined) setTimeout(() => { sock.destroy(); finish(); }, closeAfterMs);
    });
  });
}

function parse(reply) {
  const text = reply.toString('latin1');
  const m = /^HTTP\/1\.[01] (\d{3})/.exec(text);
  if (!m) return { status: null, headers: {}, body: '' };
  const end = text.indexOf('\r\n\r\n');
  const headers = {};
  for (const line of text.slice(0, end).split('\r\n').slice(1)) {
    const i = line.indexOf(':');
    headers[line.slice(0, i).toLowerCase()] = line.slice(i + 1).trim();
  }
  const raw = reply.subarray(Buffer.byteLength(text.slice(0, end + 4), 'latin1'));
  return { status: Number(m[1]), headers, raw, body: raw.toString('utf8') };
}

// ------------------------------------------------------------- PNG bombs

const CRC = Array.from({ length: 256 }, (_, n) => {
  let c = n;
  for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  return c >>> 0;
});
const crc32 = buf => { let c = 0xffffffff; for (const b of buf) c = CRC[(c ^ b) & 0xff] ^ (c >>> 8); return (c ^ 0xffffffff) >>> 0; };
function chunk(type, data, claimedLength = data.length) {
  const len = Buffer.alloc(4); len.writeUInt32BE(claimedLength >>> 0);
  const td = Buffer.concat([Buffer.from(type, 'latin1'), data]);
  const crc = Buffer.alloc(4); crc.writeUInt32BE(crc32(td));
  return Buffer.concat([len, td, crc]);
}
const SIG = Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);
function ihdr(w, h) {
  const d = Buffer.alloc(13); d.writeUInt32BE(w, 0); d.writeUInt32BE(h, 4); d[8] = 8; d[9] = 2;
  return chunk('IHDR', d);
}
const IEND = chunk('IEND', Buffer.alloc(0));
// header claims 100000 x 100000 (30 GB of RGB), a few bytes of data
const bombHeader = Buffer.concat([SIG, ihdr(100000, 100000), chunk('IDAT', zlib.deflateSync(Buffer.alloc(64))), IEND]);
// a small valid header, then an IDAT whose length field claims 2 GiB - 1
const bombIdat = Buffer.concat([SIG, ihdr(64, 32), chunk('IDAT', zlib.deflateSync(Buffer.alloc(16)), 0x7fffffff)]);
// a small valid header, then a tEXt (or zTXt) chunk claiming 2 GiB - 1 (41 bytes in all; libpng
// allocated the claimed size before noticing: 15 s and 2 GB of RSS, until skies.c checked chunk lengths)
const textBomb = type => Buffer.concat([SIG, ihdr(64, 32), chunk(type, Buffer.from('a'), 0x7fffffff).subarray(0, 8)]);
// a real deflate bomb: 8192 x 1025 of zeros (25 MB raw) in ~25 kB, one row past --sky-max-pixels
const bombDeflate = Buffer.concat([SIG, ihdr(8192, 1025), chunk('IDAT', zlib.deflateSync(Buffer.alloc((8192 * 3 + 1) * 1025), { level: 9 })), IEND]);
// 16384 wide, 1 high: past --sky-max-side
const bombWide = Buffer.concat([SIG, ihdr(16385, 1), chunk('IDAT', zlib.deflateSync(Buffer.alloc(16385 * 3 + 1))), IEND]);
const okSky = makePng(16, 8, (x, y) => [x * 16, y * 32, 7]);

// ------------------------------------------------------------- the table

const nest = (n, open, close, inner = '0') => open.repeat(n) + inner + close.repeat(n);
const TEN_MB = 10 * 1024 * 1024;
const bigJson = '{"camera":{"fov":60},"pad":"' + 'x'.repeat(TEN_MB) + '"}';

// Routes and the methods they do not take (every row of routes.c).
const WRONG_METHODS = [
  ['POST', '/healthz'], ['DELETE', '/readyz'], ['PUT', '/metrics'], ['POST', '/openapi.json'],
  ['PATCH', '/v1/version'], ['DELETE', '/v1/integrators'], ['POST', '/v1/render.png'], ['GET', '/v1/render'],
  ['PUT', '/v1/render'], ['GET', '/v1/trace'], ['GET', '/v1/jobs'], ['POST', '/v1/jobs/abc'],
  ['PUT', '/v1/jobs/abc/image.png'], ['POST', '/v1/skies'], ['POST', '/v1/skies/abc'], ['PATCH', '/v1/skies/abc'],
  ['POST', '/'], ['DELETE', '/index.html'], ['BREW', '/v1/render'],
];

const Q = '/v1/render.png?';
const rows = [
  // numbers: huge, negative, non-finite, in the query, the JSON body and the trace
  { name: 'query: width 1e20', bytes: get(Q + 'camera.width=99999999999999999999'), status: 422, field: 'camera.width' },
  { name: 'query: width -64', bytes: get(Q + 'camera.width=-64'), status: 422, field: 'camera.width' },
  // a name decoding to bytes that are not UTF-8 (and cut mid-character at 60 bytes): quoted escaped
  { name: 'query: a name of invalid UTF-8 without a value', bytes: get('/v1/render.png?%E2%82'), status: 400, field: '\\xe2\\x82' },
  { name: 'query: a long name of two-byte characters without a value, cut at 60 bytes', bytes: get(`/v1/render.png?${'%C3%A9'.repeat(40)}`), status: 400 },
  { name: 'query: height 0', bytes: get(Q + 'camera.height=0'), status: 422, field: 'camera.height' },
  { name: 'query: fov -45', bytes: get(Q + 'camera.fov=-45'), status: 422, field: 'camera.fov' },
  { name: 'query: fov 1e308', bytes: get(Q + 'camera.fov=1e308'), status: 422, field: 'camera.fov' },
  { name: 'query: fov 1e999 (overflows double)', bytes: get(Q + 'camera.fov=1e999'), status: 422, field: 'camera.fov' },
  { name: 'query: fov nan', bytes: get(Q + 'camera.fov=nan'), status: 422, field: 'camera.fov' },
  { name: 'query: fov -inf', bytes: get(Q + 'camera.fov=-inf'), status: 422, field: 'camera.fov' },
  { name: 'query: samples 2^31', bytes: get(Q + 'camera.samples=2147483648'), status: 422, field: 'camera.samples' },
  { name: 'query: max_steps -1', bytes: get(Q + 'integrator.max_steps=-1'), status: 422, field: 'integrator.max_steps' },
  { name: 'query: observer.r 0x10', bytes: get(Q + 'observer.r=0x10'), status: 422, field: 'observer.r' },
  { name: 'json: width 1e400 (overflows)', bytes: json('POST', '/v1/render', '{"camera":{"width":1e400}}'), status: 400 },
  { name: 'json: width -9e18', bytes: json('POST', '/v1/render', '{"camera":{"width":-9000000000000000000}}'), status: 422, field: 'camera.width' },
  { name: 'json: width 2^64 (integer overflow)', bytes: json('POST', '/v1/render', '{"camera":{"width":18446744073709551616}}'), status: 400 },
  { name: 'json: fov Infinity', bytes: json('POST', '/v1/render', '{"camera":{"fov":Infinity}}'), status: 400 },
  { name: 'json: fov -Infinity', bytes: json('POST', '/v1/render', '{"camera":{"fov":-Infinity}}'), status: 400 },
  { name: 'json: fov NaN in a job', bytes: json('POST', '/v1/jobs', '{"camera":{"fov":NaN}}'), status: 400 },
  { name: 'json: tau -1e308', bytes: json('POST', '/v1/render', '{"integrator":{"tau":-1e308}}'), status: 422, field: 'integrator.tau' },
  { name: 'trace: pixel [1e308, -1e308]', bytes: json('POST', '/v1/trace', '{"pixel":[1e308,-1e308]}'), status: 422, field: 'pixel' },
  { name: 'trace: states 1e9', bytes: json('POST', '/v1/trace', '{"pixel":[0,0],"states":1000000000}'), status: 422, field: 'states' },
  { name: 'trace: states -1', bytes: json('POST', '/v1/trace', '{"pixel":[0,0],"states":-1}'), status: 422, field: 'states' },
  // nesting
  { name: 'json: 10,000 nested arrays', bytes: json('POST', '/v1/render', nest(10000, '[', ']')), status: 400 },
  { name: 'json: 10,000 nested objects', bytes: json('POST', '/v1/render', nest(10000, '{"a":', '}')), status: 400 },
  { name: 'json: 10,000 nested arrays in a field', bytes: json('POST', '/v1/render', `{"camera":{"up":${nest(10000, '[', ']')}}}`), status: 400 },
  { name: 'trace: 10,000 nested arrays as pixel', bytes: json('POST', '/v1/trace', `{"pixel":${nest(10000, '[', ']')}}`), status: 400 },
  { name: 'json: 2000-deep arrays (under the parser limit) as a field', bytes: json('POST', '/v1/render', `{"camera":{"up":${nest(2000, '[', ']')}}}`), status: 422, field: 'camera.up' },
  // bodies: 10 MB, truncated, empty, not objects
  // A client that pushes 10 MB without waiting: the 413 is sent at once, but
  // the daemon (libmicrohttpd) then closes with the body unread, so the kernel
  // may reset the connection and discard the 413 before the client reads it.
  // Either outcome is fine as long as the daemon keeps serving; the exact 413
  // is asserted for a client that waits (Expect: 100-continue) just below.
  { name: 'json: 10 MB body (Content-Length)', bytes: json('POST', '/v1/render', bigJson), status: [413, null], field: 'body' },
  { name: 'json: 10 MB body (chunked)', bytes: request('POST', '/v1/trace', { headers: { 'Content-Type': 'application/json' }, body: bigJson, chunked: true }), status: [413, null], field: 'body' },
  { name: 'json: 10 MB announced, Expect: 100-continue', bytes: request('POST', '/v1/render', { headers: { 'Content-Type': 'application/json', Expect: '100-continue' }, contentLength: TEN_MB }), status: 413, field: 'body' },
  { name: 'sky: 100 MB announced, Expect: 100-continue', bytes: png('huge', undefined, { Expect: '100-continue' }, 100 * TEN_MB), status: 413, field: 'body' },
  { name: 'sky: 10 MB of zeros', bytes: png('zeros', Buffer.alloc(TEN_MB)), status: 422, field: 'body' },
  { name: 'json: Content-Length 4096, 20 bytes sent, then close', bytes: request('POST', '/v1/render', { headers: { 'Content-Type': 'application/json' }, body: '{"camera":{"fov":60}', contentLength: 4096 }), closeAfterMs: 300, status: null },
  { name: 'sky: Content-Length 1 MB, 100 bytes sent, then close', bytes: png('cut', okSky.subarray(0, 100), {}, 1 << 20), closeAfterMs: 300, status: null },
  { name: 'json: body shorter than its JSON (Content-Length 5)', bytes: request('POST', '/v1/render', { headers: { 'Content-Type': 'application/json' }, body: '{"cam', contentLength: 5 }), status: 400 },
  { name: 'json: empty body to /v1/render', bytes: json('POST', '/v1/render', ''), status: 400 },
  { name: 'json: empty body to /v1/trace', bytes: json('POST', '/v1/trace', ''), status: 400 },
  { name: 'json: empty body to /v1/jobs', bytes: json('POST', '/v1/jobs', ''), status: 400 },
  { name: 'sky: empty body', bytes: png('empty', Buffer.alloc(0)), status: 422, field: 'body' },
  { name: 'json: body is an array', bytes: json('POST', '/v1/render', '[]'), status: 422 },
  { name: 'json: body is null', bytes: json('POST', '/v1/trace', 'null'), status: 422 },
  { name: 'json: trailing garbage', bytes: json('POST', '/v1/render', '{} {}'), status: 400 },
  // invalid UTF-8
  { name: 'json: invalid UTF-8 in a string (ff fe)', bytes: json('POST', '/v1/render', Buffer.from([...Buffer.from('{"sky":{"kind":"image","image":"'), 0xff, 0xfe, ...Buffer.from('"}}')])), status: 400 },
  { name: 'json: overlong UTF-8 "/" (c0 af) in a string', bytes: json('POST', '/v1/render', Buffer.from([...Buffer.from('{"sky":{"image":"..'), 0xc0, 0xaf, ...Buffer.from('etc"}}')])), status: 400 },
  { name: 'json: invalid UTF-8 in a key', bytes: json('POST', '/v1/render', Buffer.from([...Buffer.from('{"'), 0xed, 0xa0, 0x80, ...Buffer.from('":1}')])), status: 400 },
  { name: 'json: lone surrogate escape \\ud800', bytes: json('POST', '/v1/trace', '{"pixel":[0,0],"methods":["\\ud800"]}'), status: 400 },
  { name: 'query: invalid UTF-8 value %ff%fe', bytes: get(Q + 'sky.kind=image&sky.image=%ff%fe'), status: 422, field: 'sky.image' },
  { name: 'query: invalid UTF-8 key %ff', bytes: get(Q + '%ff=1'), status: 422 },
  { name: 'query: invalid UTF-8 enum value', bytes: get(Q + 'integrator.method=%c3%28'), status: 422, field: 'integrator.method' },
  // path traversal and NUL bytes: sky names, scene fields, static files, job ids
  { name: 'sky: GET /v1/skies/%2e%2e', bytes: get('/v1/skies/%2e%2e'), status: 404, field: 'name' },
  { name: 'sky: PUT /v1/skies/%2e%2e', bytes: png('%2e%2e', okSky), status: 422, field: 'name' },
  { name: 'sky: PUT /v1/skies/..%2f..%2fetc', bytes: png('..%2f..%2fetc', okSky), status: 404 },
  { name: 'sky: PUT /v1/skies/abc%00evil (NUL)', bytes: png('abc%00evil', okSky), status: 422, field: 'name' },
  { name: 'sky: DELETE /v1/skies/%2fetc%2fpasswd', bytes: request('DELETE', '/v1/skies/%2fetc%2fpasswd', { headers: ADMIN }), status: 404 },
  { name: 'sky: GET /v1/skies/x%00 (NUL)', bytes: get('/v1/skies/x%00'), status: 404 },
  { name: 'scene: sky.image=../../etc/passwd', bytes: get(Q + 'sky.kind=image&sky.image=../../etc/passwd'), status: 422, field: 'sky.image' },
  { name: 'scene: sky.image=/etc/passwd', bytes: get(Q + 'sky.kind=image&sky.image=%2fetc%2fpasswd'), status: 422, field: 'sky.image' },
  { name: 'scene: sky.image=a%00b (NUL)', bytes: get(Q + 'sky.kind=image&sky.image=a%00b'), status: 422, field: 'sky.image' },
  { name: 'scene: JSON sky.image "..\\/x"', bytes: json('POST', '/v1/render', '{"sky":{"kind":"image","image":"..\\/x"}}'), status: 422, field: 'sky.image' },
  { name: 'scene: JSON sky.image with \\u0000', bytes: json('POST', '/v1/render', '{"sky":{"kind":"image","image":"a\\u0000b"}}'), status: 400 },
  { name: 'static: /../../etc/passwd', bytes: get('/../../etc/passwd'), status: 404 },
  { name: 'static: /%2e%2e%2f%2e%2e%2fetc%2fpasswd', bytes: get('/%2e%2e%2f%2e%2e%2fetc%2fpasswd'), status: 404 },
  { name: 'static: //etc/passwd', bytes: get('//etc/passwd'), status: 404 },
  { name: 'static: /index.html%00.png (NUL)', bytes: get('/index.html%00.png'), status: 404 },
  { name: 'static: /%00', bytes: get('/%00'), status: 404 },
  { name: 'static: /....//....//etc/passwd', bytes: get('/....//....//etc/passwd'), status: 404 },
  { name: 'static: absolute-form target http://x/../etc/passwd', bytes: get('http://127.0.0.1/../etc/passwd'), status: 404 },
  { name: 'jobs: GET /v1/jobs/..%2f..%2fetc', bytes: get('/v1/jobs/..%2f..%2fetc'), status: 404 },
  // PNG bombs as skies
  { name: 'sky: header claims 100000 x 100000', bytes: png('bomb', bombHeader), status: 422, field: 'body' },
  { name: 'sky: 64 x 32 header, IDAT claims 2 GiB', bytes: png('bomb', bombIdat), status: 422, field: 'body' },
  { name: 'sky: tEXt chunk claims 2 GiB (41 bytes)', bytes: png('bomb', textBomb('tEXt')), status: 422, field: 'body', maxMs: 2000 },
  { name: 'sky: zTXt chunk claims 2 GiB', bytes: png('bomb', textBomb('zTXt')), status: 422, field: 'body', maxMs: 2000 },
  { name: 'sky: deflate bomb 8192 x 1025 (25 MB from 25 kB)', bytes: png('bomb', bombDeflate), status: 422, field: 'body' },
  { name: 'sky: 16385 x 1 (past sky-max-side)', bytes: png('bomb', bombWide), status: 422, field: 'body' },
  // headers and URL
  { name: 'a 100 kB header value', bytes: request('GET', '/healthz', { headers: { 'X-Big': 'a'.repeat(100000) } }), status: 431 },
  { name: '5000 small headers', bytes: request('GET', '/healthz', { headers: Object.fromEntries(Array.from({ length: 5000 }, (_, i) => [`X-H${i}`, 'v'])) }), status: 431 },
  { name: 'a 100 kB URL', bytes: get(Q + 'camera.fov=' + '1'.repeat(100000)), status: 414 },
  { name: 'Content-Length not a number', bytes: request('POST', '/v1/render', { headers: { 'Content-Type': 'application/json' }, body: '{}', contentLength: 'abc' }), status: 400 },
  { name: 'a bad chunk size', bytes: Buffer.from('POST /v1/render HTTP/1.1\r\nHost: x\r\nConnection: close\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\nzz\r\n{}\r\n0\r\n\r\n'), status: 400 },
  { name: 'HTTP/1.1 without Host', bytes: Buffer.from('GET /healthz HTTP/1.1\r\nConnection: close\r\n\r\n'), status: 400, field: 'Host' },
  { name: 'HTTP/1.0 without Host (allowed)', bytes: Buffer.from('GET /healthz HTTP/1.0\r\n\r\n'), status: 200 },
  { name: 'a garbage request line', bytes: Buffer.from('\x16\x03\x01\x02\x00\x01\x00\x01\xfc\x03\x03 not http\r\n\r\n', 'latin1'), status: 400 },
  // parameters: unknown, repeated, too many
  { name: 'query: unknown parameter', bytes: get(Q + 'camera.zoom=2'), status: 422, field: 'camera.zoom' },
  { name: 'query: __proto__', bytes: get(Q + '__proto__.x=1'), status: 422, field: '__proto__.x' },
  { name: 'query: a parameter without a value', bytes: get(Q + 'camera.fov'), status: 400, field: 'camera.fov' },
  { name: 'query: a repeated parameter', bytes: get(Q + 'camera.width=64&camera.width=-1'), status: 400, field: 'camera.width' },
  { name: 'query: 300 parameters', bytes: get(Q + Array.from({ length: 300 }, () => 'camera.fov=60').join('&')), status: 400 },
  { name: 'json: unknown field', bytes: json('POST', '/v1/render', '{"camera":{"zoom":2}}'), status: 422, field: 'camera.zoom' },
  // content types
  { name: 'render: text/plain', bytes: json('POST', '/v1/render', '{}', { 'Content-Type': 'text/plain' }), status: 415, field: 'Content-Type' },
  { name: 'render: no Content-Type', bytes: request('POST', '/v1/render', { body: '{}' }), status: 415, field: 'Content-Type' },
  { name: 'trace: application/jsonx', bytes: json('POST', '/v1/trace', '{}', { 'Content-Type': 'application/jsonx' }), status: 415, field: 'Content-Type' },
  { name: 'jobs: multipart/form-data', bytes: json('POST', '/v1/jobs', '{}', { 'Content-Type': 'multipart/form-data; boundary=x' }), status: 415, field: 'Content-Type' },
  { name: 'sky: application/json', bytes: png('ct', okSky, { 'Content-Type': 'application/json' }), status: 415, field: 'Content-Type' },
  // wrong methods on every route
  ...WRONG_METHODS.map(([m, p]) => ({ name: `${m} ${p}`, bytes: request(m, p), status: 405, allow: true })),
];

// slow clients: one byte, then a pause longer than --connection-timeout
const slowRows = [
  { name: 'slow client: request line dribbled slower than the timeout', dribble: ['G', 'E', 'T', ' ', '/'], status: null },
  { name: 'slow client: headers sent, body dribbled slower than the timeout',
    dribble: [request('POST', '/v1/render', { headers: { 'Content-Type': 'application/json' }, contentLength: 64 }), '{', '"', 'c'], status: null },
];

function rssKb(pid) {
  return Number(/VmRSS:\s+(\d+) kB/.exec(readFileSync(`/proc/${pid}/status`, 'utf8'))[1]);
}

describe('hostile requests', () => {
  let d, port;
  before(async () => {
    d = await startDaemon(['--connection-timeout', String(CONNECTION_TIMEOUT_S), '--access-log', '0']);
    port = Number(new URL(d.url).port);
  });
  after(async () => { assert.equal((await d.stop()).code, 0, d.stderr()); });

  async function healthy(what) {
    const r = parse((await send(port, get('/healthz'))).reply);
    assert.equal(r.status, 200, `/healthz after ${what}: ${r.status}`);
  }

  test(`${rows.length + slowRows.length} hostile requests: the exact 4xx each, the daemon keeps serving, RSS bounded`, async () => {
    await healthy('start');
    const rssBefore = rssKb(d.child.pid);
    const outcomes = {};
    const failures = [];
    for (const row of rows) {
      const { reply, closedAfterMs } = await send(port, row.bytes, { closeAfterMs: row.closeAfterMs });
      const r = parse(reply);
      outcomes[r.status ?? 'closed'] = (outcomes[r.status ?? 'closed'] || 0) + 1;
      try {
        if (Array.isArray(row.status)) assert.ok(row.status.includes(r.status), `${r.status} ${r.body.slice(0, 200)}`);
        else assert.equal(r.status, row.status, `${r.status} ${r.body.slice(0, 200)}`);
        if (r.status !== null && /problem\+json/.test(r.headers['content-type'] || '')) {
          const body = JSON.parse(new TextDecoder('utf-8', { fatal: true }).decode(r.raw)); // valid UTF-8 and JSON
          assert.equal(body.status, r.status);
          assert.ok(body.type.startsWith(PROBLEM_PREFIX), body.type);
          if (row.field !== undefined) assert.equal(body.field, row.field, r.body);
        } else if (row.field !== undefined && r.status !== null) {
          assert.fail(`expected a problem+json naming ${row.field}, got ${r.headers['content-type']}`);
        }
        if (row.maxMs) assert.ok(closedAfterMs < row.maxMs, `took ${closedAfterMs} ms`);
        if (row.allow) assert.ok(r.headers.allow, 'a 405 names the allowed methods');
        await healthy(row.name);
      } catch (e) {
        failures.push(`${row.name}: ${e.message}`);
      }
    }
    for (const row of slowRows) {
      const everyMs = (CONNECTION_TIMEOUT_S + 1.5) * 1000;
      const { reply, closedAfterMs } = await send(port, null, { dribble: row.dribble, everyMs, timeoutMs: 20000 });
      const r = parse(reply);
      outcomes[r.status ?? 'closed'] = (outcomes[r.status ?? 'closed'] || 0) + 1;
      try {
        assert.equal(r.status, row.status, reply.toString('latin1').slice(0, 200));
        assert.ok(closedAfterMs < everyMs * 2, `closed after ${closedAfterMs} ms`);
        await healthy(row.name);
      } catch (e) {
        failures.push(`${row.name}: ${e.message}`);
      }
    }
    const rssAfter = rssKb(d.child.pid);
    const growthMb = (rssAfter - rssBefore) / 1024;
    console.log(`hostile: ${rows.length + slowRows.length} requests; outcomes ${JSON.stringify(outcomes)}; ` +
      `RSS ${(rssBefore / 1024).toFixed(1)} MB before, ${(rssAfter / 1024).toFixed(1)} MB after (${growthMb >= 0 ? '+' : ''}${growthMb.toFixed(1)} MB, bound ${RSS_BOUND_MB} MB)`);
    assert.deepEqual(failures, []);
    assert.ok(rows.length + slowRows.length >= 50);
    assert.ok(growthMb < RSS_BOUND_MB, `RSS grew ${growthMb.toFixed(1)} MB`);
  });
});
