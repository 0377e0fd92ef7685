// helpers.mjs — what every API test file shares: start a live daemon on
// 127.0.0.1 port 0 with a temporary --data-dir (the command comes from
// SYMRAY_SERVE_CMD, e.g. "/path/symray serve", or else the SYMRAY_SERVE
// binary ctest passes), read its URL from the listening line, assert problem
// bodies, read and write small PNGs. Uses only node's standard library.
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync, writeFileSync } from 'node:fs';
import net from 'node:net';
import { tmpdir } from 'node:os';
import path from 'node:path';
import zlib from 'node:zlib';

// SYMRAY_SERVE_CMD wins ("/path/symray serve"); then the SYMRAY_SERVE binary.
export function serveCommand() {
  const cmd = process.env.SYMRAY_SERVE_CMD || process.env.SYMRAY_SERVE;
  if (!cmd) throw new Error('set SYMRAY_SERVE_CMD ("/path/symray serve") or SYMRAY_SERVE (a binary that serves)');
  return cmd.split(/\s+/).filter(Boolean);
}

export function tempDir(prefix = 'symray-api-') {
  return mkdtempSync(path.join(tmpdir(), prefix));
}

// The credential every daemon started here accepts (--admin-token-file),
// and the header that presents it: writes and /metrics need it.
export const ADMIN_TOKEN = 'symray-test-admin-token-0123456789';
export const ADMIN = { Authorization: `Bearer ${ADMIN_TOKEN}` };

// Starts the daemon; resolves once it prints "symray: listening on http://HOST:PORT/".
// It gets a token file holding ADMIN_TOKEN unless args name one.
// Admission's seconds per ray-step is pinned (1e-10 s unless args set it):
// measured at start it would follow the machine's load, and a test would
// not know whether a render is refused up front or runs.
export async function startDaemon(args = [], { dataDir = tempDir(), keepDataDir = false } = {}) {
  const [exe, ...pre] = serveCommand();
  const pin = args.some(a => String(a).startsWith('--seconds-per-step')) ? [] : ['--seconds-per-step', '1e-10'];
  let tokens = [];
  if (!args.some(a => String(a).startsWith('--admin-token-file'))) {
    const file = path.join(mkdtempSync(path.join(tmpdir(), 'symray-token-')), 'tokens');
    writeFileSync(file, `admin ${ADMIN_TOKEN}\n`, { mode: 0o600 });
    tokens = ['--admin-token-file', file];
  }
  const child = spawn(exe, [...pre, '--bind', '127.0.0.1', '--port', '0', '--data-dir', dataDir, ...pin, ...tokens, ...args],
    { stdio: ['ignore', 'ignore', 'pipe'] });
  let stderr = '';
  child.stderr.setEncoding('utf8');
  const exited = new Promise(resolve => child.on('exit', (code, signal) => resolve({ code, signal })));
  const url = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`no listening line within 10 s:\n${stderr}`)), 10000);
    child.stderr.on('data', chunk => {
      stderr += chunk;
      const m = /symray: listening on (http:\/\/\S+?)\/\n/.exec(stderr);
      if (m) { clearTimeout(timer); resolve(m[1]); }
    });
    exited.then(({ code, signal }) => { clearTimeout(timer); reject(new Error(`exited (${code ?? signal}):\n${stderr}`)); });
  });
  const d = {
    url, child, dataDir, exited,
    stderr: () => stderr,
    async stop(signal = 'SIGTERM') {
      if (child.exitCode === null && child.signalCode === null) child.kill(signal);
      const r = await exited;
      if (!keepDataDir) rmSync(dataDir, { recursive: true, force: true });
      return r;
    },
  };
  return d;
}

export const PROBLEM_PREFIX = 'urn:symray:problem:';

// Asserts an RFC 9457 problem with this status (and type slug / field when given); returns the body.
export async function expectProblem(res, status, { type, field } = {}) {
  const text = await res.text();
  assert.equal(res.status, status, `status ${res.status}, body ${text}`);
  assert.match(res.headers.get('content-type') || '', /^application\/problem\+json/);
  assert.equal(res.headers.get('cache-control'), 'no-store');
  const body = JSON.parse(text);
  assert.equal(body.status, status);
  assert.ok(body.type.startsWith(PROBLEM_PREFIX), body.type);
  assert.equal(typeof body.title, 'string');
  assert.equal(typeof body.detail, 'string');
  assert.ok(body.detail.length > 0);
  if (type !== undefined) assert.equal(body.type, PROBLEM_PREFIX + type, text);
  if (field !== undefined) assert.equal(body.field, field, text);
  return body;
}

export async function getJson(url, init) {
  const res = await fetch(url, init);
  const text = await res.text();
  assert.equal(res.status, 200, text);
  return { res, body: JSON.parse(text) };
}

export function postJson(url, body, headers = {}) {
  return fetch(url, {
    method: 'POST', headers: { 'Content-Type': 'application/json', ...headers },
    body: typeof body === 'string' ? body : JSON.stringify(body),
  });
}

export async function metric(url, name) {
  const text = await (await fetch(url + '/metrics', { headers: ADMIN })).text();
  const line = text.split('\n').find(l => !l.startsWith('#') && l.split(' ')[0] === name);
  return line === undefined ? undefined : Number(line.split(' ').pop());
}

export async function waitFor(what, check, timeoutMs = 10000, stepMs = 50) {
  const until = Date.now() + timeoutMs;
  for (;;) {
    const v = await check();
    if (v) return v;
    if (Date.now() > until) throw new Error(`timed out waiting for ${what}`);
    await new Promise(r => setTimeout(r, stepMs));
  }
}

// --------------------------------------------------------------------- PNG

const SIGNATURE = Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);

export function pngSize(buf) {
  assert.ok(buf.length > 24 && buf.subarray(0, 8).equals(SIGNATURE), 'not a PNG');
  assert.equal(buf.toString('latin1', 12, 16), 'IHDR');
  return { width: buf.readUInt32BE(16), height: buf.readUInt32BE(20) };
}

const CRC_TABLE = Array.from({ length: 256 }, (_, n) => {
  let c = n;
  for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  return c >>> 0;
});
function crc32(buf) {
  let c = 0xffffffff;
  for (const b of buf) c = CRC_TABLE[(c ^ b) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}
function chunk(type, data) {
  const len = Buffer.alloc(4); len.writeUInt32BE(data.length);
  const td = Buffer.concat([Buffer.from(type, 'latin1'), data]);
  const crc = Buffer.alloc(4); crc.writeUInt32BE(crc32(td));
  return Buffer.concat([len, td, crc]);
}

// An 8-bit RGB PNG whose pixel (x, y) is colour(x, y) -> [r, g, b].
export function makePng(width, height, colour) {
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(width, 0); ihdr.writeUInt32BE(height, 4);
  ihdr[8] = 8; ihdr[9] = 2; // 8-bit RGB
  const raw = Buffer.alloc((width * 3 + 1) * height);
  for (let y = 0; y < height; y++)
    for (let x = 0; x < width; x++) raw.set(colour(x, y), y * (width * 3 + 1) + 1 + x * 3);
  return Buffer.concat([SIGNATURE, chunk('IHDR', ihdr), chunk('IDAT', zlib.deflateSync(raw)), chunk('IEND', Buffer.alloc(0))]);
}

// Sends raw bytes on a fresh connection and resolves with the raw reply
// (or '' if the server closed without one). localAddress binds the client
// end (127.0.0.2 is a second client on loopback).
export function rawRequest(url, bytes, { closeAfterMs, localAddress } = {}) {
  const { hostname, port } = new URL(url);
  return new Promise((resolve, reject) => {
    const sock = net.connect({ port: Number(port), host: hostname, localAddress });
    let reply = '';
    sock.on('data', d => { reply += d; });
    sock.on('error', () => resolve(reply));
    sock.on('close', () => resolve(reply));
    sock.on('connect', () => {
      sock.write(bytes);
      if (closeAfterMs !== undefined) setTimeout(() => sock.destroy(), closeAfterMs);
    });
    sock.setTimeout(15000, () => { sock.destroy(); reject(new Error('raw request timed out')); });
  });
}

// The same, byte-exact: resolves { reply (Buffer), closed (the server closed
// or reset the connection), ms (until then, or until waitMs passed) }.
// halfClose shuts the client's sending side after the bytes (shutdown(SHUT_WR)).
export function exchange(url, bytes, { localAddress, halfClose = false, waitMs = 5000 } = {}) {
  const { hostname, port } = new URL(url);
  return new Promise(resolve => {
    const sock = net.connect({ port: Number(port), host: hostname, localAddress, allowHalfOpen: true });
    const chunks = [];
    const t0 = performance.now();
    let done = false;
    const finish = closed => {
      if (done) return;
      done = true;
      clearTimeout(timer);
      sock.destroy();
      resolve({ reply: Buffer.concat(chunks), closed, ms: performance.now() - t0 });
    };
    const timer = setTimeout(() => finish(false), waitMs);
    sock.on('data', d => chunks.push(d));
    sock.on('end', () => finish(true));
    sock.on('error', () => finish(true));
    sock.on('close', () => finish(true));
    sock.on('connect', () => { sock.write(bytes); if (halfClose) sock.end(); });
  });
}

// ------------------------------------------------------------------ scenes

// A fast scene (closed-form integrator) and a deliberately slow one (every
// pixel traced with the default integrator at tau 0.04 rg, the step the
// default used before kahanli8-grouped at 0.15: the sizes below were chosen
// for its cost; mode direct where the scene has a mode). sceneHasMode()
// tells which, from /openapi.json.
export async function sceneHasMode(url) {
  const { body } = await getJson(url + '/openapi.json');
  return !!body.components.schemas.Scene.properties.mode;
}

export function fastQuery(extra = '') {
  return `camera.width=64&camera.height=36&integrator.method=exact${extra}`;
}

const SLOW_TAU = 0.04;

export function slowScene(hasMode, width, height, extra = {}) {
  const s = { camera: { width, height, ...(extra.camera || {}) }, ...extra };
  s.camera = { width, height, ...(extra.camera || {}) };
  s.integrator = { tau: SLOW_TAU, ...(extra.integrator || {}) };
  if (hasMode) s.mode = 'direct';
  return s;
}

export function slowQuery(hasMode, width, height, extra = '') {
  return `camera.width=${width}&camera.height=${height}&integrator.tau=${SLOW_TAU}${hasMode ? '&mode=direct' : ''}${extra}`;
}

// Decodes an 8-bit RGB (colour type 2), non-interlaced PNG — what symray
// writes — into { width, height, rgb: Buffer of width * height * 3 }.
export function decodePngRgb(buf) {
  const { width, height } = pngSize(buf);
  assert.equal(buf[24], 8, 'bit depth 8');
  assert.equal(buf[25], 2, 'colour type RGB');
  assert.equal(buf[28], 0, 'not interlaced');
  const idat = [];
  for (let at = 8; at < buf.length;) {
    const len = buf.readUInt32BE(at), type = buf.toString('latin1', at + 4, at + 8);
    if (type === 'IDAT') idat.push(buf.subarray(at + 8, at + 8 + len));
    at += 12 + len;
  }
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * 3, rgb = Buffer.alloc(stride * height);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)], line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; x++) {
      const a = x >= 3 ? rgb[y * stride + x - 3] : 0, b = y > 0 ? rgb[(y - 1) * stride + x] : 0;
      const c = x >= 3 && y > 0 ? rgb[(y - 1) * stride + x - 3] : 0;
      let p = 0;
      if (f === 1) p = a;
      else if (f === 2) p = b;
      else if (f === 3) p = (a + b) >> 1;
      else if (f === 4) {
        const pa = Math.abs(b - c), pb = Math.abs(a - c), pc = Math.abs(a + b - 2 * c);
        p = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      rgb[y * stride + x] = (line[x] + p) & 0xff;
    }
  }
  return { width, height, rgb };
}
