// slowloris.mjs — one IP holds as many trickling connections as it can
// while a second IP is served (issue 12, defect 4). The attacker, bound to
// 127.0.0.2, keeps ATTACKERS connections open, each sending a request line
// and then one header line every 3 s, and opens a new one whenever the
// daemon closes one (a 429 past --connections-per-ip, or the --head-timeout
// deadline). Meanwhile 127.0.0.1 asks /healthz and a small uncached render.
// Passes when every probe is answered 200, /healthz within HEALTH_MS (p90)
// and the render within 2x its unloaded median (+ RENDER_SLACK_MS), and no
// trickling connection outlives --head-timeout by more than a second.
// Not in ctest (about 40 s): scripts/load.sh runs it; or
//   SYMRAY_SERVE_CMD="build/symray serve" node tests/load/slowloris.mjs
// env: ATTACKERS (200), ATTACK_SECONDS (25, attack length), HEALTH_MS (100),
//      RENDER_SLACK_MS (10), SERVE_ARGS (extra daemon flags).
import net from 'node:net';

import { getJson, startDaemon } from '../api/helpers.mjs';

const ATTACKERS = Number(process.env.ATTACKERS || 200);
const SECONDS = Number(process.env.ATTACK_SECONDS || 25);
const HEALTH_MS = Number(process.env.HEALTH_MS || 100);
const RENDER_SLACK_MS = Number(process.env.RENDER_SLACK_MS || 10);
const HEAD_TIMEOUT_S = 10; // the daemon's default, which this run keeps
const ATTACKER = '127.0.0.2';

const sleep = ms => new Promise(r => setTimeout(r, ms));
const quantile = (xs, q) => { const s = [...xs].sort((a, b) => a - b); return s[Math.min(s.length - 1, Math.floor(q * s.length))]; };

// One request on its own connection: its status ('refused' when it got no
// answer within 10 s) and how long it took.
async function timed(url) {
  const t0 = performance.now();
  try {
    const res = await fetch(url, { headers: { Connection: 'close' }, signal: AbortSignal.timeout(10000) });
    await res.arrayBuffer();
    return { status: res.status, ms: performance.now() - t0 };
  } catch {
    return { status: 'refused', ms: performance.now() - t0 };
  }
}

let fovStep = 0;
const renderUrl = base => `${base}/v1/render.png?camera.width=64&camera.height=36&integrator.method=exact&camera.fov=${(30 + 1e-4 * ++fovStep).toFixed(4)}`;

const d = await startDaemon(['--access-log', '0', ...(process.env.SERVE_ARGS || '').split(/\s+/).filter(Boolean)]);
const { port } = new URL(d.url);
let failed = false;
const fail = msg => { console.error(`slowloris: FAIL: ${msg}`); failed = true; };

try {
  // unloaded
  for (let k = 0; k < 5; k++) await timed(renderUrl(d.url)); // the observer's deflection table, warm code paths
  const quietHealth = [], quietRender = [];
  for (let k = 0; k < 20; k++) quietHealth.push((await timed(`${d.url}/healthz`)).ms);
  for (let k = 0; k < 15; k++) quietRender.push((await timed(renderUrl(d.url))).ms);

  // the attack
  let running = true, opened = 0, refused = 0, open = 0, maxOpen = 0, longest = 0;
  const attacker = async () => {
    while (running) {
      const t0 = performance.now();
      await new Promise(resolve => {
        const sock = net.connect({ port: Number(port), host: '127.0.0.1', localAddress: ATTACKER });
        let timer, got = '', connected = false;
        sock.on('connect', () => {
          connected = true;
          opened++; open++; maxOpen = Math.max(maxOpen, open);
          sock.write('GET /healthz HTTP/1.1\r\nHost: x\r\n');
          timer = setInterval(() => { if (running) sock.write('X-a: b\r\n'); else sock.destroy(); }, 3000);
        });
        sock.on('data', c => { got += c; });
        const done = () => {
          clearInterval(timer);
          if (/^HTTP\/1\.1 429/.test(got)) refused++;
          else longest = Math.max(longest, performance.now() - t0);
          if (connected) open--;
          resolve();
        };
        sock.on('close', done);
        sock.on('error', () => {});
      });
      await sleep(250); // then straight back
    }
  };
  const attackers = Array.from({ length: ATTACKERS }, attacker);
  await sleep(2000); // the attack in place

  const health = [], render = [], statuses = {};
  const until = performance.now() + SECONDS * 1000;
  while (performance.now() < until) {
    const h = await timed(`${d.url}/healthz`);
    const r = await timed(renderUrl(d.url));
    health.push(h.ms);
    render.push(r.ms);
    for (const s of [h.status, r.status]) statuses[s] = (statuses[s] || 0) + 1;
    await sleep(400);
  }
  running = false;
  await Promise.all(attackers);
  const { body } = await getJson(`${d.url}/healthz`);

  const q = xs => `median ${quantile(xs, 0.5).toFixed(1)}, p90 ${quantile(xs, 0.9).toFixed(1)}, max ${Math.max(...xs).toFixed(1)}`;
  console.log(`slowloris: ${ATTACKERS} trickling connections wanted from ${ATTACKER} for ${SECONDS} s: ` +
    `${opened} opened, ${refused} refused with 429, at most ${maxOpen} open at once (client side, the refused included), ` +
    `the longest held ${(longest / 1000).toFixed(1)} s`);
  console.log(`slowloris: /healthz from 127.0.0.1 unloaded ${q(quietHealth)} ms; under attack ${q(health)} ms (${health.length} probes)`);
  console.log(`slowloris: 64x36 render from 127.0.0.1 unloaded ${q(quietRender)} ms; under attack ${q(render)} ms`);
  console.log(`slowloris: probe statuses ${JSON.stringify(statuses)}; afterwards ${JSON.stringify(body)}`);
  if (Object.keys(statuses).some(s => s !== '200')) fail(`a probe was not answered 200: ${JSON.stringify(statuses)}`);
  if (quantile(health, 0.9) > HEALTH_MS) fail(`/healthz p90 ${quantile(health, 0.9).toFixed(1)} ms > ${HEALTH_MS} ms`);
  const bound = 2 * quantile(quietRender, 0.5) + RENDER_SLACK_MS;
  if (quantile(render, 0.5) > bound) fail(`render median ${quantile(render, 0.5).toFixed(1)} ms > 2x unloaded + ${RENDER_SLACK_MS} = ${bound.toFixed(1)} ms`);
  if (longest > (HEAD_TIMEOUT_S + 1) * 1000) fail(`a trickling connection was held ${(longest / 1000).toFixed(1)} s (--head-timeout ${HEAD_TIMEOUT_S})`);
} finally {
  const { code } = await d.stop();
  if (code !== 0) fail(`the daemon exited ${code}:\n${d.stderr()}`);
}
console.log(failed ? 'slowloris: FAIL' : 'slowloris: pass');
process.exit(failed ? 1 : 0);
