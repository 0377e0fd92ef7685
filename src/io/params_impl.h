/* params_impl.h — private to src/io: how one row of the parameter table
 * (symray_io.h) is written into an sr_scene from JSON and from text, and
 * compared. The JSON parser, sr_scene_set and the canonical form go through
 * these, so a field's type, range and messages exist once. (What other
 * layers read of a row — its choices, its value and default as text or
 * JSON, its range — is public, in symray_io.h.)
 *
 * Conventions of the rows, beyond what symray_io.h says:
 *  - ENUM with choices == NULL takes its choices from the integrator registry
 *    (sr_method_count / sr_method_at) at run time; sr_param_choice_* walk
 *    either kind, so callers never read choices directly.
 *  - ENUM choices[i] is the enum value i (sr_sky_kind, sr_frame, sr_step_policy,
 *    sr_mode, sr_output).
 *  - VEC3: min and max bound every component.
 *  - STRING: min and max bound the length in bytes.
 *  - nullable NUMBER (sky.radius): null is +infinity; text also takes "inf".
 *  - nullable VEC3 (camera.forward): null is "unset" (forward_set = 0).
 *  - Text is parsed in the C numeric locale ('.' decimal point).
 */
#ifndef SR_PARAMS_IMPL_H
#define SR_PARAMS_IMPL_H

#include <jansson.h>

#include "symray_io.h"

/* A JSON value's type as error messages name it ("number", "string", ...). */
const char *sr_json_type_name(const json_t *v);

/* Sets the field from a JSON value or from text after checking type,
 * integrality and range; messages name p->path and the rule. The scene is
 * untouched on error. Text: numbers, "x,y,z" (optionally in [ ]), enum
 * names, "null" where nullable, "inf" / "infinity" for sky.radius;
 * surrounding blanks are ignored. */
sr_status sr_param_apply_json(const sr_param *p, const json_t *v, sr_scene *s, sr_error *err);
sr_status sr_param_apply_text(const sr_param *p, const char *text, sr_scene *s, sr_error *err);

/* Equality as the canonical form sees it (an unset camera.forward ignores
 * its components; 0 == -0). */
int sr_param_equal(const sr_param *p, const sr_scene *a, const sr_scene *b);
int sr_param_scenes_equal(const sr_scene *a, const sr_scene *b);

#endif
