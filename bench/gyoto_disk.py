"""gyoto_disk.py — compares GYOTO's PageThorneDisk images with symray's
per-pixel disk answers on the same camera (run by bench/gyoto_disk.sh; needs
/usr/bin/python3 with numpy and PIL). Not a test.

  gyoto_disk.py compare W H MAPS GYOTO.fits GYOTO_TIGHT.fits PNG_DIR
  gyoto_disk.py variant W H MAPS GYOTO.fits CPU LABEL   (one row: a GYOTO setting's pixels, g error, cost)
  gyoto_disk.py run COMMAND...   (prints its CPU and wall seconds)
  gyoto_disk.py scenery TOL PATH R THETA FOV W EXTRA   (GYOTO's scene of the disk; EXTRA follows OuterRadius)

With --impact-coords in GYOTO's FITS (its second HDU), also where GYOTO put
each hit: how far off the plane and how far from exact's radius.

MAPS: what `disk_maps maps` wrote ([table, direct, exact] x [hit, r, g,
order, bolometric] x H x W doubles, rows top first). GYOTO's FITS cube holds
its quantities (named by the QUANT_n keys) over its square W x W screen, row
1 at the bottom, computed on the middle H rows (jmin..jmax) only: those rows
are cut out and flipped to symray's top-first order. `compare` prints the
comparison as markdown and writes the side-by-side PNGs into PNG_DIR. Every
difference is measured against symray's `exact` (the closed form), never
against another integrator.
"""
import math
import os
import resource
import subprocess
import sys
import time

import numpy as np
from PIL import Image

MODES = ("table", "direct", "exact")
FIELDS = ("hit", "r", "g", "order", "bolometric")


def load_maps(path, w, h):
    a = np.fromfile(path, dtype=np.float64)
    a = a.reshape(len(MODES), len(FIELDS), h, w)
    return {m: {f: a[i, j] for j, f in enumerate(FIELDS)} for i, m in enumerate(MODES)}


def read_fits(path):
    """Every HDU of a FITS file as (header cards key -> text, data): big-endian
    BITPIX -64 or -32, axes in numpy order."""
    with open(path, "rb") as f:
        raw = f.read()
    hdus, pos = [], 0
    while pos < len(raw):
        head = {}
        while True:
            block = raw[pos:pos + 2880].decode("ascii")
            pos += 2880
            cards = [block[k:k + 80] for k in range(0, 2880, 80)]
            for c in cards:
                if c[8:10] == "= ":
                    head[c[:8].strip()] = c[10:].split("/")[0].strip().strip("'").strip()
            if any(c[:8].strip() == "END" for c in cards):
                break
        kind = {"-64": ">f8", "-32": ">f4"}[head["BITPIX"]]
        shape = [int(head["NAXIS%d" % (k + 1)]) for k in range(int(head["NAXIS"]))][::-1]
        n = int(np.prod(shape))
        data = np.frombuffer(raw, dtype=kind, count=n, offset=pos).reshape(shape).astype(np.float64)
        hdus.append((head, data))
        pos += -(-n * np.dtype(kind).itemsize // 2880) * 2880
    return hdus


def rows_of(a, h):
    """symray's H rows, top first, of a GYOTO array over its square screen
    (rows first, row 1 at the bottom)."""
    n = a.shape[0]
    if a.shape[0] not in (h, a.shape[1]):
        sys.exit("gyoto_disk.py: GYOTO array %s, expected %d or %d rows" % (a.shape, h, a.shape[1]))
    if n != h:  # the whole square screen, zeros outside jmin..jmax
        a = a[(n - h) // 2:(n + h) // 2]
    return np.flipud(a)


def load_gyoto(path, w, h):
    hdus = read_fits(path)
    head, cube = hdus[0]
    names = [head["QUANT_%d" % (k + 1)] for k in range(cube.shape[0])]
    if cube.shape[2] != w:
        sys.exit("gyoto_disk.py: %s holds %s, expected rows of %d" % (path, cube.shape, w))
    q = {n: rows_of(cube[k], h) for k, n in enumerate(names)}
    g = q["Redshift"]
    out = {"hit": (g > 0).astype(float), "g": np.where(g > 0, g, np.nan), "bolometric": q["User4"]}
    for head, data in hdus[1:]:  # --impact-coords: the disk's point (t r theta phi ...) then the photon's
        if head.get("EXTNAME") == "Gyoto Impact Coordinates":
            imp = rows_of(data, h)
            out["r"] = np.where(g > 0, imp[..., 1] / 2, np.nan)  # M = rg / 2
            out["theta"] = np.where(g > 0, imp[..., 2], np.nan)
    return out


def interior(mask):
    """Pixels whose 8 neighbours share their fate in mask: away from the edges."""
    m = mask.astype(bool)
    p = np.pad(m, 1, mode="edge")
    same = np.ones_like(m)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            same &= p[1 + dy:1 + dy + m.shape[0], 1 + dx:1 + dx + m.shape[1]] == m
    return same


def stats(x):
    x = np.abs(x[np.isfinite(x)])
    return (x.max(), np.median(x), x.size) if x.size else (np.nan, np.nan, 0)


def colour_signed(t):
    """t in [-1, 1]: red (-1), white (0), blue (+1); not finite: dark grey."""
    rgb = np.ones(t.shape + (3,))
    ok = np.isfinite(t)
    t = np.clip(np.where(ok, t, 0), -1, 1)
    blue, red = t > 0, t < 0
    rgb[blue, 0] = rgb[blue, 1] = 1 - t[blue]
    rgb[red, 1] = rgb[red, 2] = 1 + t[red]
    rgb[~ok] = 0.12
    return rgb


def colour_log_g(g):
    """g on a log scale: white at 1, blue for blueshift (full at g >= 2^0.6), red for redshift
    (full at g <= 2^-0.6)."""
    return colour_signed(np.log2(g) / 0.6)


def colour_hot(x):
    x = np.clip(np.where(np.isfinite(x), x, 0), 0, 1) ** 0.5
    return np.stack([np.clip(3 * x, 0, 1), np.clip(3 * x - 1, 0, 1), np.clip(3 * x - 2, 0, 1)], axis=-1)


def side_by_side(left, right, path, scale=4, gap=8):
    h, w, _ = left.shape
    out = np.ones((h * scale, 2 * w * scale + gap, 3))
    out[:, : w * scale] = np.kron(left, np.ones((scale, scale, 1)))
    out[:, w * scale + gap:] = np.kron(right, np.ones((scale, scale, 1)))
    Image.fromarray((255 * out + 0.5).astype(np.uint8)).save(path)


def compare(w, h, maps_path, gyoto_path, tight_path, png_dir):
    s = load_maps(maps_path, w, h)
    gy, gt = load_gyoto(gyoto_path, w, h), load_gyoto(tight_path, w, h)
    ex = s["exact"]
    known = np.isfinite(ex["hit"])
    inner = interior(np.where(known, ex["hit"], 0)) & known
    disk_in = inner & (ex["hit"] == 1)
    print("## Masks (%dx%d = %d pixels; %d on the disk by exact, %d of them interior)\n" %
          (w, h, w * h, int(np.nansum(ex["hit"])), int(disk_in.sum())))
    print("| against exact | pixels that disagree | on an edge of exact's mask | interior |")
    print("|---|---:|---:|---:|")
    where = {}
    for name, m in (("GYOTO", gy["hit"]), ("GYOTO tight", gt["hit"]), ("symray table", s["table"]["hit"]),
                    ("symray direct", s["direct"]["hit"])):
        bad = known & (m != ex["hit"])
        where[name] = np.argwhere(bad)
        print("| %s | %d | %d | %d |" % (name, bad.sum(), (bad & ~inner).sum(), (bad & inner).sum()))
    print()
    for name, idx in where.items():
        if 0 < len(idx) <= 40:
            desc = []
            for y, x in idx:
                r = ex["r"][y, x]
                desc.append("(%d,%d) exact %s" % (x, y, "r %.4f rg" % r if np.isfinite(r) else "no hit"))
            print("%s disagrees at (x,y): %s\n" % (name, "; ".join(desc)))
    print("## g = nu_obs / nu_emit over the %d interior disk pixels\n" % disk_in.sum())
    print("| | max abs dg | median abs dg | max rel dg |")
    print("|---|---:|---:|---:|")
    gex = ex["g"]
    rows = (("GYOTO (1e-6) - exact", gy["g"]), ("GYOTO (tight) - exact", gt["g"]),
            ("symray table - exact", s["table"]["g"]), ("symray direct - exact", s["direct"]["g"]),
            ("GYOTO (1e-6) - symray table", gy["g"] - s["table"]["g"] + gex))
    for name, g in rows:
        d = np.where(disk_in, g - gex, np.nan)
        mx, med, _ = stats(d)
        rel, _, _ = stats(d / gex)
        print("| %s | %.2e | %.2e | %.2e |" % (name, mx, med, rel))
    for name, g in rows[:2]:
        d = np.where(disk_in, np.abs(g - gex), np.nan)
        y, x = np.unravel_index(np.nanargmax(d), d.shape)
        every = np.abs(np.where(np.isfinite(g) & np.isfinite(gex), g - gex, np.nan))
        rings = ex["order"] >= 1
        ring = stats(np.where(rings, every, np.nan))
        print("\n%s: largest at pixel (%d, %d) (x right, y down), exact r %.3f rg, order %d. Over every pixel "
              "both call disk (edges included): max %.2e; over the %d of them of order >= 1 (the photon ring, "
              "all on edges): max %.2e, median %.2e" % (name, x, y, ex["r"][y, x], ex["order"][y, x],
                                                          stats(every)[0], ring[2], ring[0], ring[1]))
    print("\nWhere GYOTO puts the hit (its --impact-coords), over the interior disk pixels:\n")
    print("| | max abs(theta - 90 deg) | median | hits above the plane (theta < 90 deg) | "
          "max abs(r - exact r) / r | median |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, q in (("GYOTO (1e-6)", gy), ("GYOTO (tight)", gt)):
        if "r" in q:
            dth = np.where(disk_in, q["theta"] - np.pi / 2, np.nan)
            off = stats(dth)
            dr = stats(np.where(disk_in, (q["r"] - ex["r"]) / ex["r"], np.nan))
            print("| %s | %.2e rad | %.2e rad | %d of %d | %.2e | %.2e |" %
                  (name, off[0], off[1], np.sum(dth < 0), off[2], dr[0], dr[1]))
    print("\ng on the disk: %.4f (receding edge) to %.4f (approaching side)\n" %
          (np.nanmin(np.where(disk_in, gex, np.nan)), np.nanmax(np.where(disk_in, gex, np.nan))))
    # intensity: GYOTO's User4 is its bolometric I = F_GYOTO(r) g^4 in its own
    # dimensionless unit; symray's is g^4 F(r) with F's maximum 1
    lit = disk_in & (s["table"]["bolometric"] > 0)
    ratio = np.where(lit, gy["bolometric"] / np.where(lit, s["table"]["bolometric"], 1.0), np.nan)
    rr = ex["r"]
    med = np.nanmedian(ratio)
    dev = np.abs(ratio / med - 1)
    print("## Bolometric intensity (units differ: GYOTO's I = F(r) g^4 / (4 pi^2 ...), symray's g^4 F(r) / F_max)\n")
    y, x = np.unravel_index(np.nanargmax(dev), dev.shape)
    print("GYOTO / symray over the interior disk pixels: median %.6e, largest relative deviation from it %.2e "
          "(at exact r %.4f rg, where F(r) is %.3g of its largest), median %.2e" %
          (med, dev[y, x], rr[y, x], s["table"]["bolometric"][y, x] / s["table"]["g"][y, x] ** 4, np.nanmedian(dev)))
    bands = [(3, 4), (4, 6), (6, 9), (9, 12), (12, 15)]
    print("\n| r (rg) | pixels | GYOTO / symray, relative to the median |\n|---|---:|---:|")
    for lo, hi in bands:
        sel = np.isfinite(ratio) & (rr >= lo) & (rr < hi)
        if sel.any():
            print("| %g-%g | %d | %.2e |" % (lo, hi, sel.sum(), np.nanmean(ratio[sel]) / med - 1))
    print()
    bright = max(np.nanmax(gy["bolometric"]), 1e-300)
    side_by_side(colour_hot(gy["bolometric"] / bright), colour_hot(s["table"]["bolometric"] * med / bright),
                 "%s/disk-gyoto-intensity.png" % png_dir)
    side_by_side(colour_log_g(gy["g"]), colour_log_g(s["table"]["g"]), "%s/disk-gyoto-redshift.png" % png_dir)
    # where the masks disagree: grey both disk, white GYOTO only, orange symray only
    both = (gy["hit"] == 1) & (s["table"]["hit"] == 1)
    rgb = np.full((h, w, 3), 0.12)
    rgb[both] = 0.55
    rgb[(gy["hit"] == 1) & ~both] = (1, 1, 1)
    rgb[(s["table"]["hit"] == 1) & ~both] = (1, 0.55, 0.1)
    dg = np.where(disk_in, gy["g"] - gex, np.nan)
    scale = np.nanpercentile(np.abs(dg), 99)  # one pixel's outlier would wash the rest out
    print("disk-gyoto-diff.png: right, GYOTO (1e-6) g - exact g over the interior disk pixels, blue +%.2e, red "
          "-%.2e (the 99th percentile of abs dg; larger ones clipped)\n" % (scale, scale))
    side_by_side(rgb, colour_signed(dg / scale), "%s/disk-gyoto-diff.png" % png_dir)


def variant(w, h, maps_path, path, cpu, label):
    """One markdown row for a GYOTO variant: its disk pixels against exact's,
    the masks' disagreements, its g error over exact's interior disk pixels,
    its CPU per pixel."""
    ex = load_maps(maps_path, w, h)["exact"]
    gy = load_gyoto(path, w, h)
    known = np.isfinite(ex["hit"])
    disk_in = interior(np.where(known, ex["hit"], 0)) & known & (ex["hit"] == 1)
    bad = known & (gy["hit"] != ex["hit"])
    mx, med, _ = stats(np.where(disk_in, gy["g"] - ex["g"], np.nan))
    print("| %s | %d of %d | %d | %.2e | %.2e | %.3g us |" % (label, np.nansum(gy["hit"]), np.nansum(ex["hit"]),
                                                              bad.sum(), mx, med, 1e6 * float(cpu) / (w * h)))


M = 0.5  # symray's rg = 1, GYOTO's lengths in M = rg / 2


def scenery_xml(tol, r, theta, fov, n, astrobj, tail):
    """GYOTO's scenery for symray's camera: a Schwarzschild hole (KerrBL at
    spin 0), the eye at r rg, colatitude theta rad, phi 0, looking at the
    hole (GYOTO's Rectilinear pinhole) with a field of fov deg over n x n
    pixels, the Astrobj block astrobj, rkf78 at AbsTol = RelTol = tol, then
    the lines tail (quantities and the like), each of its lines indented."""
    return f"""<?xml version="1.0" encoding="UTF-8" standalone="no"?>
<Scenery>
  <Metric kind="KerrBL"><Spin>0.</Spin></Metric>
  <Screen>
    <Position>1000. {float(r) / M!r} {theta!r} 0.</Position>
    <Time unit="geometrical_time">1000.</Time>
    <FieldOfView unit="degree">{fov}</FieldOfView>
    <AngleKind>Rectilinear</AngleKind>
    <Resolution>{n}</Resolution>
  </Screen>
{astrobj}
  <Integrator>runge_kutta_fehlberg78</Integrator>
  <AbsTol>{tol}</AbsTol>
  <RelTol>{tol}</RelTol>
{tail}
</Scenery>
"""


def disk_scenery(tol, path, r, theta, fov, n, extra):
    """The disk's scene at tolerance tol into path: Page-Thorne from 3 to 15
    rg, extra after OuterRadius (RMax, and whatever a variant changes), the
    eye at colatitude theta deg; GYOTO's g and its User4 (the emission)."""
    astrobj = f"""  <Astrobj kind="PageThorneDisk">
    <InnerRadius>{3 / M!r}</InnerRadius>
    <OuterRadius>{15 / M!r}</OuterRadius>{extra}
  </Astrobj>"""
    tail = """  <MinimumTime>-1000.</MinimumTime>
  <Quantities>User4 Redshift</Quantities>"""
    with open(path, "w") as f:
        f.write(scenery_xml(tol, r, math.radians(float(theta)), fov, n, astrobj, tail))


def run(argv):
    """Runs argv; prints the CPU seconds (user + system) it and its children
    used, and its wall seconds."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    done = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    wall = time.monotonic() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit("%s: %s failed:\n%s" % (os.path.basename(sys.argv[0]), " ".join(argv), done.stderr.decode()[-2000:]))
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    print("%.3f %.3f" % (cpu, wall))


if __name__ == "__main__":
    if len(sys.argv) > 2 and sys.argv[1] == "run":
        run(sys.argv[2:])
    elif len(sys.argv) == 9 and sys.argv[1] == "scenery":
        disk_scenery(*sys.argv[2:9])
    elif len(sys.argv) == 8 and sys.argv[1] == "variant":
        variant(int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5], sys.argv[6], sys.argv[7])
    elif len(sys.argv) == 8 and sys.argv[1] == "compare":
        compare(int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], sys.argv[5], sys.argv[6], sys.argv[7])
    else:
        sys.exit(__doc__)
