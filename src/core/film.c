/* film.c — a film's frames as still scenes. Frame k of animation.path is a
 * plain scene (its animation fields back at their defaults), so a frame is
 * rendered, cached, traced and checked exactly as any still: turn (the
 * camera's yaw once round), zoom (the ladder's framing at a fractional
 * rung), orbit and infall (the moving eye along its geodesic). Owns the
 * film's rules and the frames' geometry; must not render, encode or
 * allocate (src/io/film.c encodes, render.c draws).
 */
#include <math.h>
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
    switch (film->animation.path) {
    case SR_FILM_ZOOM:
        if (!(film->rg > 0))
            return sr_fail_rule(err, SR_ERR_RULE, "rg", "a zoom film zooms toward the shadow's edge: rg must be > 0",
                                "%s", "");
        if (from + rungs > SR_LADDER_MAX_RUNG)
            return sr_fail_rule(err, SR_ERR_RULE, "animation.rungs",
                                "animation.from_rung + animation.rungs must be at most the ladder's deepest rung",
                                " (got %d + %d > %d)", from, rungs, SR_LADDER_MAX_RUNG);
        if (rungs % 2 != 0)
            return sr_fail_rule(err, SR_ERR_RULE, "animation.rungs",
                                "animation.rungs must be even: the same stars come back every second rung, so only "
                                "an even count loops without a jump",
                                " (got %d)", rungs);
        break;
    case SR_FILM_INFALL:
        if (!(film->animation.to_r > film->rg && film->animation.to_r < film->observer.r))
            return sr_fail_rule(err, SR_ERR_RULE, "animation.to_r",
                                "animation.to_r must be greater than rg and less than observer.r",
                                " (got animation.to_r = %.15g, rg = %.15g, observer.r = %.15g)",
                                film->animation.to_r, film->rg, film->observer.r);
        break;
    case SR_FILM_ORBIT:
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

sr_status sr_film_frame(const sr_scene *film, int k, sr_scene *frame, sr_error *err)
{
    sr_status st = sr_film_validate(film, err);
    if (st != SR_OK)
        return st;
    const int n = film->animation.frames;
    if (k < 0 || k >= n)
        return sr_fail_range(err, "frame", 0, n - 1, 0, "a frame must be in [0, %d] (got %d)", n - 1, k);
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
    case SR_FILM_INFALL:
        break;
    }
    return sr_fail_rule(err, SR_ERR_RULE, "animation.path", "animation.path orbit and infall need a moving eye",
                        "%s", "");
}
