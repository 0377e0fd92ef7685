#!/usr/bin/env node
/* view-stats.mjs — how a rendered view reads at a glance, measured on its
 * pixels: the mean luminance (Rec. 709 luma of the 8-bit sRGB values, 0 to
 * 255), the share of pixels at most 20/255, and the shadow's contrast (the
 * mean luma of the ring just outside the shadow, 1.0 to 1.3 times its
 * angular radius, less that inside 0.9 of it). For a camera that looks at
 * the hole (yaw, pitch 0).
 *
 *   node scripts/view-stats.mjs URL-or-file.png [--rg 1] [--r 20] [--fov 60]
 *
 * The PNG is 8-bit RGB or RGBA, non-interlaced (what symray writes).
 */
import fs from 'node:fs';
import zlib from 'node:zlib';

const args = process.argv.slice(2);
const opt = (name, def) => { const i = args.indexOf(`--${name}`); return i >= 0 ? Number(args[i + 1]) : def; };
const src = args.find(a => !a.startsWith('--') && !/^[0-9.]+$/.test(a));
if (!src) { console.error('usage: view-stats.mjs URL-or-file.png [--rg 1] [--r 20] [--fov 60]'); process.exit(2); }

const bytes = /^https?:/.test(src) ? Buffer.from(await (await fetch(src)).arrayBuffer()) : fs.readFileSync(src);

/* The decoded rows: {w, h, ch, px} with px[(y * w + x) * ch + k]. */
function decode(buf) {
  let o = 8, w = 0, h = 0, ch = 3;
  const idat = [];
  while (o < buf.length) {
    const len = buf.readUInt32BE(o), type = buf.toString('ascii', o + 4, o + 8), data = buf.subarray(o + 8, o + 8 + len);
    if (type === 'IHDR') {
      w = data.readUInt32BE(0); h = data.readUInt32BE(4);
      if (data[8] !== 8 || data[12] !== 0) throw new Error('only 8-bit non-interlaced PNGs');
      ch = { 2: 3, 6: 4 }[data[9]];
      if (!ch) throw new Error('only RGB or RGBA PNGs');
    } else if (type === 'IDAT') idat.push(data);
    o += 12 + len;
  }
  const raw = zlib.inflateSync(Buffer.concat(idat)), stride = w * ch, px = Buffer.alloc(stride * h);
  for (let y = 0; y < h; y++) {
    const f = raw[y * (stride + 1)], line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; x++) {
      const a = x >= ch ? px[y * stride + x - ch] : 0, b = y ? px[(y - 1) * stride + x] : 0;
      const c = x >= ch && y ? px[(y - 1) * stride + x - ch] : 0;
      const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
      const pred = [0, a, b, (a + b) >> 1, pa <= pb && pa <= pc ? a : pb <= pc ? b : c][f];
      px[y * stride + x] = (line[x] + pred) & 255;
    }
  }
  return { w, h, ch, px };
}

const { w, h, ch, px } = decode(bytes);
const rg = opt('rg', 1), r = opt('r', 20), fov = opt('fov', 60) * Math.PI / 180;
const psi = Math.asin(Math.min(1, 1.5 * Math.sqrt(3) * rg / r * Math.sqrt(1 - rg / r)));
const focal = (w / 2) / Math.tan(fov / 2);
let sum = 0, dark = 0, inS = 0, nIn = 0, ring = 0, nRing = 0;
for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) {
  const k = (y * w + x) * ch, L = 0.2126 * px[k] + 0.7152 * px[k + 1] + 0.0722 * px[k + 2];
  sum += L; dark += L <= 20;
  const ang = Math.atan(Math.hypot(x + 0.5 - w / 2, y + 0.5 - h / 2) / focal);
  if (ang < 0.9 * psi) { inS += L; nIn++; } else if (ang >= psi && ang <= 1.3 * psi) { ring += L; nRing++; }
}
const out = { width: w, height: h, mean_luma: +(sum / (w * h)).toFixed(2), dark_share: +(dark / (w * h)).toFixed(3),
  shadow_luma: nIn ? +(inS / nIn).toFixed(2) : null, ring_luma: nRing ? +(ring / nRing).toFixed(2) : null };
out.shadow_contrast = out.ring_luma !== null && out.shadow_luma !== null ? +(out.ring_luma - out.shadow_luma).toFixed(2) : null;
console.log(JSON.stringify(out));
