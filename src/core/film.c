/* film.c — a film's frames as still scenes. Frame k of animation.path is a
 * plain scene (its animation fields back at their defaults), so a frame is
 * rendered, cached, traced and checked exactly as any still: turn (the
 * camera's yaw once round), zoom (the ladder's framing at a fractional
 * rung), orbit and infall (the moving eye along its geodesic). Owns the
 * film's rules and the frames' geometry; must not render, encode or
 * allocate (src/io/webp_io.c encodes, render.c draws).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "symray.h"

static const double FILM_PI = 3.14159265358979323846;

/* to_r by value: a canonical scene spells every field out, a following one
 * as its value, and reads back as given. */
int sr_scene_is_still(const sr_scene *s)
{
    sr_scene d;
    sr_scene_defaults(&d);
    return s->animation.path == d.animation.path && s->animation.frames == d.animation.frames &&
           s->animation.fps == d.animation.fps && s->animation.to_r == sr_default_film_to_r(s->rg) &&
           s->animation.from_rung == d.animation.from_rung && s->animation.rungs == d.animation.rungs &&
           s->animation.quality == d.animation.quality && s->animation.lossless == d.animation.lossless;
}

sr_status sr_film_validate(const sr_scene *film, sr_error *err)
{
    sr_status st = sr_scene_validate(film, err);
    if (st != SR_OK)
        return st;
    const int from = film->animation.from_rung, rungs = film->animation.rungs;
    const sr_motion m = film->observer.motion;
    const int thin = film->disk.kind != SR_DISK_NONE;
    switch (film->animation.path) {
    case SR_FILM_ORBIT:
        if (m != SR_MOTION_STATIC && m != SR_MOTION_ORBIT)
            return sr_fail_rule(err, SR_ERR_RULE, "observer.motion",
                                "animation.path orbit moves the eye on its orbit: observer.motion must be orbit (or "
                                "left static)",
                                "%s", sr_motion_name(m));
        if (!(film->observer.r > SR_PHOTON_SPHERE * film->rg) || film->observer.theta == 0.0 ||
            film->observer.theta == 180.0) { /* the orbit's own rules, named as the moving eye names them */
            sr_scene orbiting = *film;
            orbiting.observer.motion = SR_MOTION_ORBIT;
            return sr_scene_validate(&orbiting, err);
        }
        if (thin && film->observer.r >= film->disk.inner && film->observer.r <= film->disk.outer)
            return sr_fail_rule(err, SR_ERR_RULE, "animation.path",
                                "an orbit crosses the plane z = 0 at its radius: with a disk, observer.r must lie "
                                "outside [disk.inner, disk.outer]",
                                "observer.r = %.15g in [%.15g, %.15g]", film->observer.r, film->disk.inner,
                                film->disk.outer);
        break;
    case SR_FILM_INFALL:
        if (m != SR_MOTION_STATIC && m != SR_MOTION_INFALL)
            return sr_fail_rule(err, SR_ERR_RULE, "observer.motion",
                                "animation.path infall lets the eye fall: observer.motion must be infall (or left "
                                "static)",
                                "%s", sr_motion_name(m));
        if (!(film->rg > 0))
            return sr_fail_rule(err, SR_ERR_RULE, "rg", "a fall needs a hole: rg must be > 0", "%s", "");
        if (!(film->animation.to_r > film->rg && film->animation.to_r < film->observer.r))
        {
            char rule[160];
            snprintf(rule, sizeof rule, "animation.to_r must be greater than rg = %.15g and less than observer.r = "
                     "%.15g", film->rg, film->observer.r);
            return sr_fail_rule(err, SR_ERR_RULE, "animation.to_r", rule, "%.15g", film->animation.to_r);
        }
        if (thin && film->observer.theta == 90.0 && film->animation.to_r <= film->disk.outer &&
            film->observer.r >= film->disk.inner)
            return sr_fail_rule(err, SR_ERR_RULE, "animation.to_r",
                                "a fall in the plane z = 0 must not enter the disk: [animation.to_r, observer.r] "
                                "must miss [disk.inner, disk.outer]",
                                "[%.15g, %.15g] and [%.15g, %.15g]", film->animation.to_r, film->observer.r,
                                film->disk.inner, film->disk.outer);
        break;
    case SR_FILM_ZOOM:
        if (m != SR_MOTION_STATIC)
            return sr_fail_rule(err, SR_ERR_RULE, "observer.motion",
                                "animation.path zoom is a static eye's: observer.motion must be static",
                                "%s", sr_motion_name(m));
        if (!(film->rg > 0))
            return sr_fail_rule(err, SR_ERR_RULE, "rg", "a zoom film zooms toward the shadow's edge: rg must be > 0",
                                "%s", "");
        if (from + rungs > SR_LADDER_MAX_RUNG)
            return sr_fail_rule(err, SR_ERR_RULE, "animation.rungs",
                                "animation.from_rung + animation.rungs must be at most the ladder's deepest rung",
                                "%d + %d > %d", from, rungs, SR_LADDER_MAX_RUNG);
        if (rungs % 2 != 0)
            return sr_fail_rule(err, SR_ERR_RULE, "animation.rungs",
                                "animation.rungs must be even: the same stars come back every second rung, so only "
                                "an even count loops without a jump",
                                "%d", rungs);
        break;
    case SR_FILM_TURN:
        break;
    }
    return SR_OK;
}

/* The camera's yaw turned by angle a about its own up: forward toward right. */
static sr_status turned(const sr_scene *film, double a, sr_scene *frame, sr_error *err)
{
    sr_camera cam;
    sr_status st = sr_camera_from_scene(film, &cam, err);
    if (st != SR_OK)
        return st;
    const double c = cos(a), s = sin(a);
    for (int i = 0; i < 3; i++) {
        frame->camera.forward[i] = c * cam.forward[i] + s * cam.right[i];
        frame->camera.up[i] = cam.up[i];
    }
    frame->camera.forward_set = 1;
    return SR_OK;
}

/* v in the basis (a, b, c) and back: the camera keeps its place in the
 * eye's frame (r-hat, direction of motion, the orbit's normal). */
static void to_basis(const double v[3], const double a[3], const double b[3], const double c[3], double out[3])
{
    out[0] = v[0] * a[0] + v[1] * a[1] + v[2] * a[2];
    out[1] = v[0] * b[0] + v[1] * b[1] + v[2] * b[2];
    out[2] = v[0] * c[0] + v[1] * c[1] + v[2] * c[2];
}

static void from_basis(const double x[3], const double a[3], const double b[3], const double c[3], double out[3])
{
    for (int i = 0; i < 3; i++)
        out[i] = x[0] * a[i] + x[1] * b[i] + x[2] * c[i];
}

/* The eye at orbital angle alpha along its circular geodesic: the great
 * circle through its start in the plane of r-hat and phi-hat, moving along
 * phi-hat at first with the orbit's speed sqrt(M / (r - 2M)). In the plane
 * z = 0 every frame is motion orbit; elsewhere the eastward rule of
 * observer.motion orbit no longer points along the path, so the frame
 * states its velocity. */
static sr_status orbiting(const sr_scene *still, double alpha, sr_scene *frame, sr_error *err)
{
    /* the start's axes and orbital velocity, as the moving eye owns them */
    sr_scene start = *still;
    start.observer.motion = SR_MOTION_ORBIT;
    sr_observer_frame axes;
    sr_observer_frame_from_scene(&start, &axes);
    double v0[3], p[3], t[3], n[3];
    sr_observer_velocity(&start, v0);
    const double *er = axes.er, *eth = axes.eth, *eph = axes.eph;
    const double speed = sqrt(v0[0] * v0[0] + v0[1] * v0[1] + v0[2] * v0[2]);
    const double c = cos(alpha), s = sin(alpha);
    for (int i = 0; i < 3; i++) {
        p[i] = c * er[i] + s * eph[i];
        t[i] = -s * er[i] + c * eph[i];
        n[i] = -eth[i]; /* r-hat x phi-hat */
    }
    *frame = *still;
    frame->observer.theta = acos(p[2] > 1 ? 1 : p[2] < -1 ? -1 : p[2]) * 180.0 / FILM_PI;
    frame->observer.phi = atan2(p[1], p[0]) * 180.0 / FILM_PI;
    if (still->observer.theta == 90.0) {
        frame->observer.theta = 90.0;
        frame->observer.motion = SR_MOTION_ORBIT;
    } else {
        frame->observer.motion = SR_MOTION_VELOCITY;
        frame->observer.velocity_set = 1;
        for (int i = 0; i < 3; i++)
            frame->observer.velocity[i] = speed * t[i];
    }
    double x[3];
    if (still->camera.forward_set) {
        to_basis(still->camera.forward, er, eph, n, x);
        from_basis(x, p, t, n, frame->camera.forward);
    }
    to_basis(still->camera.up, er, eph, n, x);
    from_basis(x, p, t, n, frame->camera.up);
    return sr_scene_validate(frame, err);
}

sr_status sr_film_frame(const sr_scene *film, int k, sr_scene *frame, sr_error *err)
{
    sr_status st = sr_film_validate(film, err);
    if (st != SR_OK)
        return st;
    const int n = film->animation.frames;
    if (k < 0 || k >= n)
        return sr_fail_range(err, "frame", 0, n - 1, 0, "", "%d", k);
    sr_scene still = *film;
    sr_scene defaults;
    sr_scene_defaults(&defaults);
    still.animation = defaults.animation; /* a frame is a still */
    sr_scene_sync_follows(&still);
    const double f = (double)k / n; /* the film's fraction at frame k: frame n would be frame 0 again */
    switch (film->animation.path) {
    case SR_FILM_TURN:
        *frame = still;
        return turned(&still, 2.0 * FILM_PI * f, frame, err);
    case SR_FILM_ZOOM:
        return sr_zoom_scene(&still, film->animation.from_rung, film->animation.from_rung + film->animation.rungs, f,
                             frame, err);
    case SR_FILM_ORBIT:
        return orbiting(&still, 2.0 * FILM_PI * f, frame, err);
    case SR_FILM_INFALL: {
        /* from rest at infinity, dr/dtau = -sqrt(rg / r): r^(3/2) falls
         * linearly in proper time; the last frame is at to_r */
        const double a = pow(film->observer.r, 1.5), b = pow(film->animation.to_r, 1.5);
        *frame = still;
        frame->observer.motion = SR_MOTION_INFALL;
        if (k == n - 1)
            frame->observer.r = film->animation.to_r;
        else if (k > 0) /* frame 0 is the film's own eye, exactly */
            frame->observer.r = pow(a - (a - b) * k / (n - 1), 2.0 / 3.0);
        return sr_scene_validate(frame, err);
    }
    }
    return sr_fail(err, SR_ERR_INTERNAL, "animation.path", "unknown animation.path");
}
