/* camera.c — the eye's pinhole camera (the convention), in the
 * eye's own frame (a moving eye's: observer.c maps its directions).
 * Hole at the origin; P = r (sin th cos ph, sin th sin ph, cos th);
 * f = normalize(forward), right = normalize(f x up), u = right x f,
 * t = tan(fov/2); pixel centre (i + 0.5, j + 0.5) looks along
 * normalize(f + t (2x/W - 1) right + t (H/W) (1 - 2y/H) u). */
#include <math.h>
#include <string.h>

#include "symray.h"

static const double DEG = 3.14159265358979323846 / 180.0;

static void cross(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

static double norm3(const double a[3]) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

sr_status sr_camera_from_scene(const sr_scene *s, sr_camera *cam, sr_error *err)
{
    double th = s->observer.theta * DEG, ph = s->observer.phi * DEG, r = s->observer.r;
    cam->position[0] = r * sin(th) * cos(ph);
    cam->position[1] = r * sin(th) * sin(ph);
    cam->position[2] = r * cos(th);
    double f[3];
    for (int i = 0; i < 3; i++)
        f[i] = s->camera.forward_set ? s->camera.forward[i] : -cam->position[i];
    double fn = norm3(f);
    if (!(fn > 0 && isfinite(fn)))
        return sr_fail_rule(err, SR_ERR_RULE, "camera.forward", "camera.forward must be a non-zero finite vector", "%s", "");
    for (int i = 0; i < 3; i++)
        cam->forward[i] = f[i] / fn;
    double right[3];
    cross(cam->forward, s->camera.up, right);
    double rn = norm3(right);
    if (!(rn > 1e-9 * norm3(s->camera.up))) { /* up parallel to forward: use x */
        const double x[3] = {1, 0, 0};
        cross(cam->forward, x, right);
        rn = norm3(right);
        if (!(rn > 1e-9)) {
            const double y[3] = {0, 1, 0};
            cross(cam->forward, y, right);
            rn = norm3(right);
        }
    }
    for (int i = 0; i < 3; i++)
        cam->right[i] = right[i] / rn;
    cross(cam->right, cam->forward, cam->up);
    if (!(s->camera.fov > 0 && s->camera.fov < 180))
        return sr_fail_range(err, "camera.fov", 0, 180, 1, "degrees", "%g", s->camera.fov);
    cam->tan_half_fov = tan(0.5 * s->camera.fov * DEG);
    cam->width = s->camera.width;
    cam->height = s->camera.height;
    cam->moving = s->observer.motion != SR_MOTION_STATIC;
    sr_observer_velocity(s, cam->velocity);
    return SR_OK;
}

void sr_camera_direction(const sr_camera *cam, double x, double y, double d[3])
{
    double t = cam->tan_half_fov;
    double a = t * (2.0 * x / cam->width - 1.0);
    double b = t * ((double)cam->height / cam->width) * (1.0 - 2.0 * y / cam->height);
    for (int i = 0; i < 3; i++)
        d[i] = cam->forward[i] + a * cam->right[i] + b * cam->up[i];
    double n = norm3(d);
    for (int i = 0; i < 3; i++)
        d[i] /= n;
}

void sr_ray_setup_from_scene(const sr_scene *s, const sr_camera *cam, sr_ray_setup *setup)
{
    memset(setup, 0, sizeof *setup);
    setup->rg = s->rg;
    setup->sky_radius = s->sky.radius;
    memcpy(setup->position, cam->position, sizeof setup->position);
    if (s->disk.kind != SR_DISK_NONE) { /* crossings recorded, and traced out to the disk's rim */
        setup->plane_crossings = 1;
        setup->keep_until_r = s->disk.outer;
    }
}
