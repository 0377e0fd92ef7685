/* browser.mjs — what the page's browser tests share: Debian's chromium,
 * headless, driven by playwright-core, against a live `symray serve` on
 * 127.0.0.1 with a free port, and the helpers that wait for the page.
 *
 *   SYMRAY_SERVE  the daemon binary `symray` (`symray serve` is run); default
 *                 build/symray
 *   CHROMIUM      the browser (default /usr/bin/chromium)
 *   SCREENSHOTS   where screenshots and the daemon's log go (default $TMPDIR/symray-web)
 *
 * Without chromium or without node_modules (npm ci here) `skip` holds the
 * reason; the test files print it as a SKIP line and pass (ctest reads
 * that line: SKIP_REGULAR_EXPRESSION).
 */
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import zlib from 'node:zlib';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
export const root = path.resolve(here, '../..');
const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';
const SERVE = process.env.SYMRAY_SERVE || path.join(root, 'build', 'symray');
export const SHOTS = process.env.SCREENSHOTS || path.join(os.tmpdir(), 'symray-web');
const WEB_DIR = path.join(root, 'web');

let chromium = null, why = '';
if (!fs.existsSync(CHROMIUM)) why = `no browser at ${CHROMIUM} (apt-get install -y chromium)`;
else {
  try { ({ chromium } = await import('playwright-core')); } catch (e) { why = `playwright-core is not installed (npm ci in tests/web): ${e.message}`; }
}
if (why) console.log(`SKIP: ${why}`);
export const skip = why || false;

/* The operator's upload token, in the daemon's --admin-token-file. */
export const UPLOAD_TOKEN = 'symray-web-test-token-0123456789';

/* A daemon, a browser and one page: s.base (the daemon's URL, ending in
 * '/'), s.page, s.browser, s.consoleErrors; s.stop() ends them. `extra`:
 * more arguments for `symray serve`; `log`: the daemon log's file name. */
export async function startSession({ extra = [], log = 'daemon.log', viewport = { width: 1366, height: 900 } } = {}) {
  fs.mkdirSync(SHOTS, { recursive: true });
  const s = { consoleErrors: [] };
  s.dataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'symray-web-data-'));
  fs.writeFileSync(path.join(s.dataDir, 'tokens'), `operator ${UPLOAD_TOKEN}\n`);
  const args = ['--bind', '127.0.0.1', '--port', '0', '--web-dir', WEB_DIR, '--data-dir', s.dataDir,
    '--admin-token-file', path.join(s.dataDir, 'tokens'), ...extra];
  const serve = path.basename(SERVE) === 'symray' ? [SERVE, 'serve', ...args] : [SERVE, ...args];
  s.daemon = spawn(serve[0], serve.slice(1), { stdio: ['ignore', 'ignore', 'pipe'] });
  let text = '';
  await new Promise((ok, bad) => {
    const timer = setTimeout(() => bad(new Error(`the daemon printed no URL in 15 s:\n${text}`)), 15000);
    const file = fs.createWriteStream(path.join(SHOTS, log));
    s.daemon.stderr.on('data', d => {
      text += d;
      file.write(d);
      const m = /listening on (http:\/\/\S+?)\/?\s/.exec(text);
      if (m && !s.base) { s.base = m[1] + '/'; clearTimeout(timer); ok(); }
    });
    s.daemon.on('exit', code => { clearTimeout(timer); if (!s.base) bad(new Error(`the daemon exited (${code}):\n${text}`)); });
  });
  s.browser = await chromium.launch({ executablePath: CHROMIUM, headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', '--no-first-run', '--disable-default-apps'] });
  s.page = await s.browser.newPage({ viewport });
  s.page.on('console', m => { if (m.type() === 'error') s.consoleErrors.push(m.text()); });
  s.page.on('pageerror', e => s.consoleErrors.push(`page error: ${e.message}`));
  s.stop = async () => {
    if (s.browser) await s.browser.close();
    if (s.daemon && s.daemon.exitCode === null) {
      const exited = new Promise(ok => s.daemon.on('exit', ok));
      s.daemon.kill('SIGTERM');
      await exited;
    }
    fs.rmSync(s.dataDir, { recursive: true, force: true });
  };
  return s;
}

/* The image element's state, read in the page. */
export const imageState = page => page.evaluate(() => {
  const i = document.querySelector('#view');
  return { src: i.getAttribute('src') || '', complete: i.complete, w: i.naturalWidth, h: i.naturalHeight };
});

/* Waits until the view shows an image other than `oldSrc`, loaded and non-empty. */
export async function nextImage(page, oldSrc, timeout = 60000) {
  await page.waitForFunction(old => {
    const i = document.querySelector('#view');
    return i.getAttribute('src') && i.getAttribute('src') !== old && i.complete && i.naturalWidth > 0 &&
      document.querySelector('#busy').hidden;
  }, oldSrc, { timeout });
  return imageState(page);
}

/* A w x h RGB PNG, a smooth colour field (an equirectangular sky). */
export function makePng(w, h) {
  const crcTable = Array.from({ length: 256 }, (_, n) => {
    let c = n;
    for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    return c >>> 0;
  });
  const crc = buf => { let c = 0xffffffff; for (const b of buf) c = crcTable[(c ^ b) & 0xff] ^ (c >>> 8); return (c ^ 0xffffffff) >>> 0; };
  const chunk = (type, data) => {
    const len = Buffer.alloc(4); len.writeUInt32BE(data.length);
    const td = Buffer.concat([Buffer.from(type, 'ascii'), data]);
    const c = Buffer.alloc(4); c.writeUInt32BE(crc(td));
    return Buffer.concat([len, td, c]);
  };
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(w, 0); ihdr.writeUInt32BE(h, 4); ihdr[8] = 8; ihdr[9] = 2;
  const raw = Buffer.alloc((3 * w + 1) * h);
  for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) {
    const o = y * (3 * w + 1) + 1 + 3 * x;
    raw[o] = (255 * x / w) | 0; raw[o + 1] = (255 * y / h) | 0; raw[o + 2] = 160;
  }
  return Buffer.concat([Buffer.from([137, 80, 78, 71, 13, 10, 26, 10]), chunk('IHDR', ihdr),
    chunk('IDAT', zlib.deflateSync(raw)), chunk('IEND', Buffer.alloc(0))]);
}
