"""gyoto_ray.py — GYOTO's photons on symray's ray camera: where each lands on
the sky sphere, its error against symray's closed form, and its cost (run by
bench/gyoto_ray.sh; needs /usr/bin/python3 with numpy and GYOTO's python3-gyoto).
Not a test.

  gyoto_ray.py scenery TOL PATH R FOV N SKY   (writes GYOTO's Scenery XML)
  gyoto_ray.py trace MAPS N XML STRIDE REPEAT [ERRORS.npy]   (one key=value line for one TOL)
  gyoto_ray.py run COMMAND...   (prints its CPU and wall seconds, children included)
  gyoto_ray.py report GYOTO_LINES SYMRAY_LINES [CLI_LINES]   (the markdown tables)

MAPS: what `ray_maps maps` wrote ([fate, sky xyz, direction xyz, b, swept] x
N x N doubles, rows top first, lengths in rg). GYOTO's lengths are in M = rg
/ 2: the eye at R rg is at 2R M, the sky sphere at SKY rg is RMax = 2 SKY M.

How GYOTO's photon reaches the sky sphere r = 2 SKY M exactly. GYOTO's
Photon::hit stops a photon at the first step that ends beyond its Astrobj's
RMax while flying outward (and a falling one at the horizon), so the last
stored point lies past the sphere by up to one step (there r is large and the
step too). From that point (r_L, theta_L, phi_L and GYOTO's 4-velocity there)
the photon is carried back to the sphere along the exact Schwarzschild orbit:
in its orbit plane (spanned by the position and the angular velocity), with u
= M / r, the in-plane angle it sweeps between the sphere and r_L is

    dpsi = int_{u_L}^{u_R} b' du / sqrt(1 - b'^2 u^2 (1 - 2u)),   b' = L / (E M),

from GYOTO's E = (1 - 2M/r) dt/dlambda and L = r^2 |angular velocity|. Out
there b' u < 0.01 (b' < 15 on this camera, u < 1/2000), so the integrand is
analytic and within 3e-5 of 1 on the interval, its nearest singularity (b' u ~
1) over 100 interval-lengths away: 10-point Gauss-Legendre is exact to
rounding (against 20 and 40 points the difference stays below 1e-18 rad for b'
up to 15 and r_L up to 8000 M). dpsi itself is below 0.01 rad, so a relative
error in GYOTO's b' moves the carried point by less than 0.01 of it: the carry
adds nothing near 1e-10 rad, and what is left is GYOTO's own state at r_L. The
carry check (in the report's notes) repeats the carry from the stored point
before the last (inside the sphere, carried outward): the two answers differ
by GYOTO's error over its last step plus the carry's (at TOL 1e-15 they agree
to ~3e-15 rad, so the carry's own error is below that). Chosen over GYOTO's own Worldline
interpolation (getCoord at chosen dates), which takes one fixed fourth-order
Runge-Kutta step from each stored neighbour and blends the two: over GYOTO's
last step out there (hundreds of M) that is nowhere near exact to 1e-10.

Timing: the thread CPU time (time.thread_time) of Photon::hit alone, one
photon after another on this one thread, the median of REPEAT passes over the
same photons (the first also measures the errors); the photon's set-up from
the screen pixel (Screen::getRayCoord), reading its worldline back and the
carry are not timed. The photon is the Scenery's own (Scenery::clonePhoton:
the XML's integrator, tolerances and step limits), as GYOTO's image loop uses
it.

Pixels: GYOTO's rectilinear screen puts pixel (i, j), 1-based, at tangent-
plane offsets delta (i - (N+1)/2) and delta (j - (N+1)/2), delta = 2
tan(fov/2) / N, j up; symray's pixel (x, y), 0-based, y down, is at (2t/N)(x +
1/2 - N/2) across and (2t/N)(N/2 - y - 1/2) up, t = tan(fov/2): the same point
when i = x + 1 and j = N - y. `trace` checks it on every pixel: the direction
GYOTO starts each photon along (from its 4-velocity, in the static frame)
against the direction symray traces that pixel's ray along (MAPS), the dir
check in the report's notes (and trace stops if it passes 1e-9 rad). A
mirrored or transposed camera would show there as ~0.1 rad, and in the sky
errors as O(1) instead of ~TOL.
"""
import math
import sys
import time

import numpy as np

from gyoto_disk import M, run, scenery_xml  # the lengths' unit, a command's timer and the scene, shared with the disk's bench

FIELDS = ("fate", "sx", "sy", "sz", "dx", "dy", "dz", "b", "swept")
ESCAPED, CAPTURED = 0, 1  # sr_ray_status
B_CRIT = 2.598076211353316  # b_c / rg = 3 sqrt(3) / 2 (SR_CRITICAL_B)
GL_X, GL_W = np.polynomial.legendre.leggauss(10)


def load_maps(path, n):
    a = np.fromfile(path, dtype=np.float64).reshape(len(FIELDS), n, n)
    return dict(zip(FIELDS, a))


def scenery(tol, path, r, fov, n, sky):
    # The Astrobj is one no photon meets: a FixedStar of radius 0.5 M at the
    # centre, inside the horizon (2 M), where every falling photon has already
    # stopped. Its Impact test is then two distance evaluations a step (its
    # SafetyValue, 1.1 radius^2 + 0.1 = 0.375 M^2, is below every r^2 a photon
    # reaches, so GYOTO never searches a step for a closest approach). It
    # exists for its RMax: the sky sphere, where GYOTO stops the photon.
    # DeltaMaxOverDistance: a UniformSphere caps each step at 0.1 of the
    # distance to its centre (here 0.1 r), which at TOL 1e-6 doubles GYOTO's
    # cost; with no surface to find, the steps are left to the tolerance
    # (GYOTO's own DeltaMaxOverR = 1, a step at most r, stays: lifting it
    # changes nothing measurable) -- GYOTO at its fastest on this camera.
    astrobj = f"""  <Astrobj kind="FixedStar">
    <Position>0. 0. 0.</Position>
    <Radius>{0.5!r}</Radius>
    <RMax>{float(sky) / M!r}</RMax>
    <DeltaMaxOverDistance>1e300</DeltaMaxOverDistance>
  </Astrobj>"""
    with open(path, "w") as f:
        f.write(scenery_xml(tol, r, math.pi / 2, fov, n, astrobj, "  <Quantities>MinDistance</Quantities>"))


def basis(th, ph):
    """The flat unit vectors e_r, e_theta, e_phi at (theta, phi), in the hole's axes."""
    st, ct, sp, cp = math.sin(th), math.cos(th), math.sin(ph), math.cos(ph)
    return (np.array([st * cp, st * sp, ct]), np.array([ct * cp, ct * sp, -st]), np.array([-sp, cp, 0.0]))


def swept(bm, u0, u1):
    """The in-plane angle a photon of impact parameter bm (in M) sweeps between
    u = M/r = u0 and u1 (signed: negative when u1 < u0), by Gauss-Legendre."""
    h, c = 0.5 * (u1 - u0), 0.5 * (u1 + u0)
    u = c + h * GL_X
    return h * np.sum(GL_W * bm / np.sqrt(1.0 - bm * bm * u * u * (1.0 - 2.0 * u)))


def on_sphere(c, rsky):
    """Where the photon at GYOTO state c (t r theta phi and their dots, M = 1)
    meets r = rsky along the exact orbit: the unit vector, in the hole's axes."""
    r, th, ph = c[1], c[2], c[3]
    e_r, e_th, e_ph = basis(th, ph)
    ang = c[6] * e_th + math.sin(th) * c[7] * e_ph  # the angular velocity, d(e_r)/dlambda
    w = np.linalg.norm(ang)
    bm = r * r * w / ((1.0 - 2.0 / r) * c[4])  # L / E
    # GYOTO's photon runs forward in lambda toward the eye: seen from the eye,
    # going outward is going back in lambda. From r to rsky the angle psi
    # changes by the swept angle, along +ang when rsky < r (forward in lambda),
    # along -ang when the photon is still inside the sphere.
    dpsi = swept(bm, 1.0 / r, 1.0 / rsky)
    return math.cos(dpsi) * e_r + math.sin(dpsi) * ang / w


def start_direction(c):
    """The unit direction (hole's axes, static frame) the eye looks along for
    the photon GYOTO starts at state c: against its 3-momentum."""
    r, th, ph = c[1], c[2], c[3]
    e_r, e_th, e_ph = basis(th, ph)
    f = 1.0 - 2.0 / r
    p = c[5] / math.sqrt(f) * e_r + r * c[6] * e_th + r * math.sin(th) * c[7] * e_ph
    return -p / np.linalg.norm(p)


def angle(a, b):
    return math.atan2(np.linalg.norm(np.cross(a, b)), np.dot(a, b))


def trace(maps_path, n, xml, stride, repeat, errors_path=None):
    import gyoto.core as gc
    import gyoto.std  # noqa: F401 (registers KerrBL and FixedStar)

    ex = load_maps(maps_path, n)
    sc = gc.Factory(xml).scenery()
    scr, met, obj = sc.screen(), sc.metric(), sc.astrobj()
    rsky = obj.rMax()
    ph = sc.clonePhoton()
    c = np.zeros(8)
    last, prev = gc.vector_double(8), gc.vector_double(8)
    cpu, steps, starts = 0.0, 0, []
    err = np.full((n, n), np.nan)
    dir_check, carry_check = 0.0, 0.0
    disagree, unresolved = [], 0
    for y in range(0, n, stride):
        for x in range(0, n, stride):
            scr.getRayCoord(x + 1, n - y, c)
            starts.append(c.copy())
            want_dir = np.array([ex[k][y, x] for k in ("dx", "dy", "dz")])
            dir_check = max(dir_check, angle(start_direction(c), want_dir))
            ph.setInitialCondition(met, obj, c)
            t0 = time.thread_time()
            ph.hit()
            cpu += time.thread_time() - t0
            steps += ph.get_nelements() - 1
            ph.getCoord(ph.getImin(), last)  # GYOTO integrates back in time: the photon's end is at imin
            if last[1] > rsky:
                fate = ESCAPED
            elif last[1] < 3.0:  # stopped at the horizon (GYOTO's KerrBL stop condition)
                fate = CAPTURED
            else:
                unresolved += 1
                continue
            want = int(ex["fate"][y, x])
            if want not in (ESCAPED, CAPTURED):
                continue
            if fate != want:
                disagree.append("%d,%d,%s,%.3e" % (x, y, "escaped" if want == ESCAPED else "captured",
                                                   ex["b"][y, x] / B_CRIT - 1))
                continue
            if fate == ESCAPED:
                s = on_sphere(list(last), rsky)
                err[y, x] = angle(s, np.array([ex[k][y, x] for k in ("sx", "sy", "sz")]))
                ph.getCoord(ph.getImin() + 1, prev)
                carry_check = max(carry_check, angle(s, on_sphere(list(prev), rsky)))
    if dir_check > 1e-9:  # GYOTO's pixel is not symray's: every error would be meaningless
        sys.exit("gyoto_ray.py: GYOTO's photons start up to %.3g rad from symray's pixel directions: the "
                 "cameras differ" % dir_check)
    # the other passes: timing only, the same photons
    passes = [cpu]
    for _ in range(repeat - 1):
        cpu = 0.0
        for c in starts:
            ph.setInitialCondition(met, obj, c)
            t0 = time.thread_time()
            ph.hit()
            cpu += time.thread_time() - t0
        passes.append(cpu)
    rays = len(starts)
    e = err[np.isfinite(err)]
    wy, wx = np.unravel_index(np.nanargmax(err), err.shape)
    # how close the worst ray's orbit plane comes to the poles, where GYOTO's
    # Boyer-Lindquist theta is singular: the angle between the plane and the z axis
    e_eye = basis(starts[0][2], starts[0][3])[0]
    normal = np.cross(e_eye, [ex[k][wy, wx] for k in ("dx", "dy", "dz")])
    pole = math.degrees(math.asin(min(1.0, abs(normal[2]) / np.linalg.norm(normal))))
    if errors_path:
        np.save(errors_path, err)
    out = {"tol": "%g" % ph.absTol(), "stride": stride, "rays": rays, "repeat": repeat,
           "us_per_ray": "%.3f" % (1e6 * np.median(passes) / rays),
           "us_per_ray_min": "%.3f" % (1e6 * min(passes) / rays),
           "escaped": e.size, "max_error": "%.6e" % e.max(), "median_error": "%.6e" % np.median(e),
           "p99_error": "%.6e" % np.percentile(e, 99), "fate_disagreements": len(disagree),
           "unresolved": unresolved,
           "steps_per_ray": "%.2f" % (steps / rays), "dir_check": "%.3e" % dir_check,
           "carry_check": "%.3e" % carry_check, "worst_x": wx, "worst_y": wy,
           "worst_delta": "%.4e" % (ex["b"][wy, wx] / B_CRIT - 1), "worst_pole_deg": "%.3g" % pole,
           "disagreements": ";".join(disagree) or "-"}
    print(" ".join("%s=%s" % kv for kv in out.items()))


def parse(path):
    rows = []
    for line in open(path):
        if "=" in line:
            rows.append(dict(kv.split("=", 1) for kv in line.split()))
    return rows


def loglog(x0, y0, x1, y1, x):
    """y at x on the straight line through (x0, y0), (x1, y1) in log-log."""
    t = (math.log(x) - math.log(x0)) / (math.log(x1) - math.log(x0))
    return math.exp(math.log(y0) + t * (math.log(y1) - math.log(y0)))


def report(gyoto_path, symray_path, cli_path=None):
    """The markdown: one row per GYOTO TOL and per symray method, the notes on
    each, and the answer for symray's default (the first symray row)."""
    g, s = parse(gyoto_path), parse(symray_path)
    cli = {r["tol"]: r for r in parse(cli_path)} if cli_path else {}
    f = lambda r, k, fmt: fmt % float(r[k])
    print("| code | setting | pixels | us/ray (1 thread) | max sky error (rad) | median | 99th percentile | "
          "fate disagreements | steps/ray | GYOTO CLI us/ray |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in g:
        sub = "" if r["stride"] == "1" else ", every %s-th pixel each way" % r["stride"]
        c = cli.get(r["tol"])
        print("| GYOTO | rkf78, TOL %s%s | %s | %s | %s | %s | %s | %s | %s | %s |" %
              (r["tol"], sub, r["rays"], f(r, "us_per_ray", "%.1f"), f(r, "max_error", "%.2e"),
               f(r, "median_error", "%.2e"), f(r, "p99_error", "%.2e"), r["fate_disagreements"],
               f(r, "steps_per_ray", "%.0f"), f(c, "us_per_ray", "%.1f") if c else "-"))
    for r in s:
        sub = "" if r["stride"] == "1" else ", every %s-th pixel each way" % r["stride"]
        print("| symray | %s, direct%s | %s | %s | %s | %s | %s | %s | %s | - |" %
              (r["method"], sub, r["rays"], f(r, "us_per_ray", "%.1f"), f(r, "max_error", "%.2e"),
               f(r, "median_error", "%.2e"), f(r, "p99_error", "%.2e"), r["fate_disagreements"],
               f(r, "steps_per_ray", "%.0f")))
    print("\nGYOTO's steps are its accepted rkf78 steps (13 evaluations each, rejected ones not counted); "
          "symray's its full composition steps.\n")
    for r in g:
        fates = "none differ" if r["disagreements"] == "-" else "; ".join(
            "(%s,%s) exact %s, b/b_c - 1 = %s" % tuple(d.split(",")) for d in r["disagreements"].split(";"))
        print("- GYOTO TOL %s: worst pixel (x %s, y %s), b/b_c - 1 = %s, its orbit plane %s deg from the poles; "
              "%s photons unresolved (neither "
              "past RMax nor at the horizon); fates against exact: %s; dir check %s rad, carry check %s rad; "
              "fastest pass %s us/ray"
              % (r["tol"], r["worst_x"], r["worst_y"], r["worst_delta"], r["worst_pole_deg"], r["unresolved"],
                 fates, r["dir_check"],
                 r["carry_check"], f(r, "us_per_ray_min", "%.1f")))
    for r in s:
        worst = "no error"
        if float(r["max_error"]) > 0:
            worst = "worst pixel (x %s, y %s)" % (r["worst_x"], r["worst_y"])
        print("- symray %s: %s; %s rays unresolved (failed, out of steps or undecided); %s evaluations/ray; "
              "fastest pass %s us/ray" % (r["method"], worst, r["unresolved"], r["evaluations_per_ray"],
                                          f(r, "us_per_ray_min", "%.1f")))
    print()
    d = s[0]
    pts = [(float(r["max_error"]), float(r["us_per_ray"]), float(r["tol"])) for r in g]
    best = min(pts)
    print("GYOTO's most accurate TOL tried: %g, max error %.2e rad at %.1f us/ray (%.2f times symray's %s)." %
          (best[2], best[0], best[1], best[1] / float(d["us_per_ray"]), d["method"]))
    print()
    print("**" + answer(g, d, "max_error", "max error") + "**")
    print()
    print("The same on the 99th percentile of each code's errors (its worst 1 % of pixels, those nearest the "
          "shadow's edge, left out): " + answer(g, d, "p99_error", "99th-percentile error"))


def answer(g, d, key, what):
    """What GYOTO costs at symray's row d's error (key: max_error or
    p99_error), from GYOTO's rows g: interpolated in log-log between the two
    TOLs that bracket it, and at the loosest TOL at least as accurate."""
    E, cost = float(d[key]), float(d["us_per_ray"])
    # (error, us/ray, TOL), loose to tight
    pts = [(float(r[key]), float(r["us_per_ray"]), float(r["tol"])) for r in g]
    pts.sort(key=lambda p: -p[2])
    best = min(pts)
    i = next((k for k, p in enumerate(pts) if p[0] <= E), None)
    if i is None:
        return ("%s at %s %.2e rad (%.1f us/ray) is more accurate than GYOTO gets at any TOL tried; at GYOTO's best "
                "(TOL %g, %.2e rad) the ratio GYOTO us / symray us = %.2f (target >= 10)." %
                (d["method"], what, E, cost, best[2], best[0], best[1] / cost))
    hit = pts[i]
    line = "%s at %s %.2e rad (%.1f us/ray): " % (d["method"], what, E, cost)
    if i > 0 and pts[i - 1][0] > E:
        lo = pts[i - 1]
        us = loglog(lo[0], lo[1], hit[0], hit[1], E)
        tol = loglog(lo[0], lo[2], hit[0], hit[2], E)
        line += ("GYOTO needs TOL ~%.2g (log-log interpolation of error and cost between TOL %g and %g) at "
                 "%.1f us/ray, ratio GYOTO us / symray us = %.2f; " % (tol, lo[2], hit[2], us, us / cost))
    return line + ("the nearest TOL at least as accurate, %g (%.2e rad, %.1f us/ray), gives ratio %.2f "
                   "(target >= 10)." % (hit[2], hit[0], hit[1], hit[1] / cost))


if __name__ == "__main__":
    a = sys.argv
    if len(a) == 8 and a[1] == "scenery":
        scenery(a[2], a[3], a[4], a[5], int(a[6]), a[7])
    elif len(a) in (7, 8) and a[1] == "trace":
        trace(a[2], int(a[3]), a[4], int(a[5]), int(a[6]), a[7] if len(a) == 8 else None)
    elif len(a) > 2 and a[1] == "run":
        run(a[2:])
    elif len(a) in (4, 5) and a[1] == "report":
        report(a[2], a[3], a[4] if len(a) == 5 else None)
    else:
        sys.exit(__doc__)
