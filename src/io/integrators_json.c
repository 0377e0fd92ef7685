/* integrators_json.c — the integrator registry as JSON: the one writer
 * behind `symray integrators --json` and GET /v1/integrators, so both give
 * the same bytes. Walks the registry (sr_method_at); knows no method. */
#include <jansson.h>
#include <stdlib.h>

#include "symray_io.h"

static json_t *frames_json(const sr_method *m)
{
    json_t *frames = json_array();
    const sr_frame all[] = {SR_FRAME_PLANAR, SR_FRAME_GLOBAL};
    for (size_t k = 0; frames && k < sizeof all / sizeof all[0]; k++)
        if (m->frames & (1u << all[k]))
            json_array_append_new(frames, json_string(sr_frame_name(all[k])));
    return frames;
}

static json_t *method_json(const sr_method *m, const sr_method *default_method)
{
    return json_pack("{s:s, s:s?, s:i, s:b, s:b, s:b, s:b, s:b, s:o, s:b, s:f}", "name", m->name, "summary", m->summary,
                     "order", m->order, "explicit", (m->flags & SR_METHOD_EXPLICIT) != 0, "implicit",
                     (m->flags & SR_METHOD_IMPLICIT) != 0, "symplectic", (m->flags & SR_METHOD_SYMPLECTIC) != 0,
                     "adaptive", (m->flags & SR_METHOD_ADAPTIVE) != 0, "closed_form",
                     (m->flags & SR_METHOD_CLOSED_FORM) != 0, "frames", frames_json(m), "default",
                     m == default_method, SR_INTEGRATOR_TAU_KEY, m->tau_rg);
}

char *sr_integrators_to_json(void)
{
    sr_integration defaults;
    sr_integration_defaults(&defaults);
    json_t *list = json_array();
    for (size_t k = 0; list && k < sr_method_count(); k++)
        if (json_array_append_new(list, method_json(sr_method_at(k), defaults.method)) != 0) {
            json_decref(list);
            list = NULL;
        }
    json_t *o = list ? json_pack("{s:o, s:{s:s?, s:s, s:s, s:f}}", "integrators", list, "default", "method",
                                 defaults.method ? defaults.method->name : NULL, "frame",
                                 sr_frame_name(defaults.frame), "step", sr_step_policy_name(defaults.step), "tau",
                                 defaults.tau)
                     : NULL;
    char *text = o ? json_dumps(o, JSON_COMPACT | JSON_ENSURE_ASCII | JSON_REAL_PRECISION(15)) : NULL;
    json_decref(o);
    return text;
}
