// attack.mjs — issue 12's goal, measured: one IP (127.0.0.3) attacks with
// everything at once while a second client (127.0.0.2) uses the service.
// The attack: ATTACKERS trickling connections (a header line every 3 s,
// reopened whenever the daemon closes one), the largest jobs admitted (mode
// direct, square, from 2048 down, as many as --jobs-per-client allows), and a trace flood
// (TRACERS connections in a loop, each trace as large as the limits admit:
// 32 methods x --max-trace-states / 32 states; half of them never read
// their reply, a quarter hang up after 100 ms). The second client asks a
// small uncached render (64 x 36) and /healthz, unloaded first, then under
// attack. Passes when every probe is answered 200, /healthz p90 within
// HEALTH_MS and the render's median within its unloaded median plus the
// larger of that median and one job piece (PIECE_MS: a render that arrives
// waits for the attacker's piece in flight, which aims at PIECE_SECONDS in
// src/server/render.c, 50 ms), + RENDER_SLACK_MS, and the daemon's peak RSS (VmHWM) stays under the
// memory bound it prints at start (src/server/memory.c).
// Default flags but --data-dir and a token file (startDaemon), and the
// seconds per step measured at start as in production.
// Not in ctest (about 50 s): scripts/load.sh runs it; or
//   SYMRAY_SERVE_CMD="build/symray serve" node tests/load/attack.mjs
// env: ATTACKERS (40), TRACERS (12), ATTACK_SECONDS (25), HEALTH_MS (100),
//      RENDER_SLACK_MS (10), PIECE_MS (50), SERVE_ARGS (extra daemon flags).
import { readFileSync } from 'node:fs';
import net from 'node:net';

import { startDaemon } from '../api/helpers.mjs';

const ATTACKERS = Number(process.env.ATTACKERS || 40);
const TRACERS = Number(process.env.TRACERS || 12);
const SECONDS = Number(process.env.ATTACK_SECONDS || 25);
const HEALTH_MS = Number(process.env.HEALTH_MS || 100);
const RENDER_SLACK_MS = Number(process.env.RENDER_SLACK_MS || 10);
const PIECE_MS = Number(process.env.PIECE_MS || 50);
const ATTACKER = '127.0.0.3';
const CLIENT = '127.0.0.2';

const sleep = ms => new Promise(r => setTimeout(r, ms));
const quantile = (xs, q) => { const s = [...xs].sort((a, b) => a - b); return s[Math.min(s.length - 1, Math.floor(q * s.length))]; };
const statusKb = (pid, key) => Number(new RegExp(`^${key}:\\s+(\\d+)`, 'm').exec(readFileSync(`/proc/${pid}/status`, 'utf8'))[1]);

// One request on a raw connection from `from`: { status, ms, bytes } ('refused' without an answer in 15 s).
// read: false never reads the reply (the socket paused); hangUpMs: destroyed after that long.
function raw(port, from, head, body = '', { read = true, hangUpMs } = {}) {
  return new Promise(resolve => {
    const t0 = performance.now();
    const sock = net.connect({ port, host: '127.0.0.1', localAddress: from });
    let got = Buffer.alloc(0), done = false;
    const finish = () => {
      if (done) return;
      done = true;
      clearTimeout(guard);
      sock.destroy();
      const m = /^HTTP\/1\.1 (\d{3})/.exec(got.toString('latin1', 0, 16));
      resolve({ status: m ? Number(m[1]) : 'refused', ms: performance.now() - t0, bytes: got.length });
    };
    const guard = setTimeout(finish, read ? 15000 : 8000);
    if (!read) sock.pause();
    sock.on('data', d => { got = Buffer.concat([got, d]); });
    sock.on('end', finish);
    sock.on('close', finish);
    sock.on('error', finish);
    sock.on('connect', () => {
      sock.write(head + body);
      if (hangUpMs !== undefined) setTimeout(finish, hangUpMs);
    });
  });
}
const get = (port, from, path) => raw(port, from, `GET ${path} HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n`);
const post = (port, from, path, json, opts) => {
  const body = JSON.stringify(json);
  return raw(port, from, `POST ${path} HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: ${Buffer.byteLength(body)}\r\nConnection: close\r\n\r\n`, body, opts);
};

let fovStep = 0;
const renderPath = () => `/v1/render.png?camera.width=64&camera.height=36&integrator.method=exact&camera.fov=${(30 + 1e-4 * ++fovStep).toFixed(4)}`;

const d = await startDaemon(['--seconds-per-step', '0', '--access-log', '0', ...(process.env.SERVE_ARGS || '').split(/\s+/).filter(Boolean)]);
const port = Number(new URL(d.url).port);
const bound = Number(/memory bound (\d+) MiB/.exec(d.stderr())[1]);
const traceStates = 10000; // --max-trace-states by default
let failed = false;
const fail = msg => { console.error(`attack: FAIL: ${msg}`); failed = true; };

try {
  // unloaded
  for (let k = 0; k < 5; k++) await get(port, CLIENT, renderPath());
  const quietHealth = [], quietRender = [];
  for (let k = 0; k < 20; k++) quietHealth.push((await get(port, CLIENT, '/healthz')).ms);
  for (let k = 0; k < 15; k++) quietRender.push((await get(port, CLIENT, renderPath())).ms);
  const rssQuiet = statusKb(d.child.pid, 'VmRSS');

  let running = true;
  const counts = { slow: {}, jobs: {}, traces: {} };
  const count = (kind, s) => { counts[kind][s] = (counts[kind][s] || 0) + 1; };

  // slow connections
  const slow = async () => {
    while (running) {
      await new Promise(resolve => {
        const sock = net.connect({ port, host: '127.0.0.1', localAddress: ATTACKER });
        let timer, got = '';
        sock.on('connect', () => {
          sock.write('GET /healthz HTTP/1.1\r\nHost: x\r\n');
          timer = setInterval(() => { if (running) sock.write('X-a: b\r\n'); else sock.destroy(); }, 3000);
        });
        sock.on('data', c => { got += c; });
        sock.on('close', () => { clearInterval(timer); count('slow', (/^HTTP\/1\.1 (\d{3})/.exec(got) || [, 'closed'])[1]); resolve(); });
        sock.on('error', () => {});
      });
      await sleep(250);
    }
  };
  // the most expensive jobs it may post (the largest square direct render admitted, as often as allowed)
  for (let side = 2048, posted = 0; side >= 256 && posted < 3; ) {
    const r = await post(port, ATTACKER, '/v1/jobs', { mode: 'direct', camera: { width: side, height: side } });
    count('jobs', `${side}: ${r.status}`);
    if (r.status === 202) posted++;
    else if (r.status === 422) side = Math.floor(side / 1.25);
    else break;
  }
  // the trace flood
  const per = Math.floor(traceStates / 32);
  const flood = async k => {
    for (let n = 0; running; n++) {
      const t = { mode: 'direct', pixel: [320 + (n % 7), 180], states: per, methods: Array(32).fill(n % 2 ? 'rk4' : 's4'),
        integrator: { tau: 0.002 } };
      const r = await post(port, ATTACKER, '/v1/trace', t, { read: k % 2 === 0, hangUpMs: k % 4 === 1 ? 100 : undefined });
      count('traces', k % 2 === 0 ? r.status : 'unread');
      if (r.status !== 200) await sleep(100);
    }
  };
  const attack = [...Array.from({ length: ATTACKERS }, slow), ...Array.from({ length: TRACERS }, (_, k) => flood(k))];
  await sleep(2000); // the attack in place

  const health = [], render = [], statuses = {};
  const until = performance.now() + SECONDS * 1000;
  while (performance.now() < until) {
    const h = await get(port, CLIENT, '/healthz');
    const r = await get(port, CLIENT, renderPath());
    health.push(h.ms);
    render.push(r.ms);
    for (const s of [h.status, r.status]) statuses[s] = (statuses[s] || 0) + 1;
    await sleep(300);
  }
  running = false;
  await Promise.all(attack);
  const hwm = statusKb(d.child.pid, 'VmHWM') / 1024;

  const q = xs => `median ${quantile(xs, 0.5).toFixed(1)}, p90 ${quantile(xs, 0.9).toFixed(1)}, max ${Math.max(...xs).toFixed(1)}`;
  console.log(`attack: from ${ATTACKER}: ${ATTACKERS} trickling connections, jobs ${JSON.stringify(counts.jobs)}, ` +
    `${TRACERS} trace connections (32 methods x ${per} states each; half unread, a quarter hung up at 100 ms) for ${SECONDS} s`);
  console.log(`attack: slow connections' answers ${JSON.stringify(counts.slow)}; traces' ${JSON.stringify(counts.traces)}`);
  console.log(`attack: /healthz from ${CLIENT} unloaded ${q(quietHealth)} ms; under attack ${q(health)} ms (${health.length} probes)`);
  console.log(`attack: 64x36 render from ${CLIENT} unloaded ${q(quietRender)} ms; under attack ${q(render)} ms`);
  console.log(`attack: probe statuses ${JSON.stringify(statuses)}; RSS unloaded ${(rssQuiet / 1024).toFixed(1)} MB, ` +
    `peak (VmHWM) ${hwm.toFixed(1)} MiB; the memory bound ${bound} MiB`);
  if (Object.keys(statuses).some(s => s !== '200')) fail(`a probe was not answered 200: ${JSON.stringify(statuses)}`);
  if (quantile(health, 0.9) > HEALTH_MS) fail(`/healthz p90 ${quantile(health, 0.9).toFixed(1)} ms > ${HEALTH_MS} ms`);
  /* 2x unloaded alone tightened whenever small renders got faster, while the wait for a piece stays */
  const quiet = quantile(quietRender, 0.5), limit = quiet + Math.max(quiet, PIECE_MS) + RENDER_SLACK_MS;
  if (quantile(render, 0.5) > limit)
    fail(`render median ${quantile(render, 0.5).toFixed(1)} ms > unloaded + max(unloaded, a ${PIECE_MS} ms job piece) + ${RENDER_SLACK_MS} = ${limit.toFixed(1)} ms`);
  if (!(hwm < bound)) fail(`peak RSS ${hwm.toFixed(1)} MiB over the bound ${bound} MiB`);
  if (!counts.traces[200]) fail('no attacking trace ran: the flood did not load the daemon');
} finally {
  const { code } = await d.stop();
  if (code !== 0) fail(`the daemon exited ${code}:\n${d.stderr().slice(-2000)}`);
}
console.log(failed ? 'attack: FAIL' : 'attack: pass');
process.exit(failed ? 1 : 0);
