/* test_server.c — the daemon's own pieces without a socket: how each kind
 * of library error becomes a problem (status, type, field, rule, bounds),
 * that every problem type has one status and one title, the problem JSON,
 * the route table's matching (404, 405 + Allow, {segment}, the static
 * fallback) and the settings table's parsing of `symray serve` flags. The
 * node API tests reach these through HTTP; here each is checked alone. */
#include <jansson.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "config.h"
#include "problem.h"
#include "routes.h"
#include "util.h"
#include "symray_io.h"

/* ------------------------------------------------------------ problems */

/* What the service must answer for each kind of library error: written
 * here from the API's documentation (README, "Errors"), not from problem.c. */
static const struct {
    sr_error_kind kind;
    int status;
    const char *slug;
} WANT[] = {
    {SR_ERR_SYNTAX, 400, "malformed-json"},  {SR_ERR_UNKNOWN_FIELD, 422, "unknown-field"},
    {SR_ERR_TYPE, 422, "wrong-type"},        {SR_ERR_RANGE, 422, "out-of-range"},
    {SR_ERR_RULE, 422, "invalid-scene"},     {SR_ERR_NOT_FOUND, 422, "unknown-sky"},
    {SR_ERR_LIMIT, 422, "limit-exceeded"},   {SR_ERR_FORMAT, 500, "io-error"},
    {SR_ERR_MEMORY, 503, "out-of-memory"},   {SR_ERR_IO, 500, "io-error"},
    {SR_ERR_CANCELLED, 409, "cancelled"},    {SR_ERR_INTERNAL, 500, "internal-error"},
};

TEST(every_error_kind_maps_to_its_documented_status_and_type)
{
    CHECK(sizeof WANT / sizeof WANT[0] == SR_ERR_INTERNAL); /* every kind but NONE is listed */
    for (size_t i = 0; i < sizeof WANT / sizeof WANT[0]; i++) {
        sr_error err;
        sr_status st = sr_fail(&err, WANT[i].kind, "camera.fov", "a message of kind %s", sr_error_kind_name(WANT[i].kind));
        srv_problem pb;
        CHECK(problem_from_sr(&pb, st, &err) == -1);
        if (pb.status != WANT[i].status || strcmp(pb.slug, WANT[i].slug) != 0)
            fprintf(stderr, "  kind %s: got %d %s, want %d %s\n", sr_error_kind_name(WANT[i].kind), pb.status,
                    pb.slug, WANT[i].status, WANT[i].slug);
        CHECK(pb.status == WANT[i].status);
        CHECK(strcmp(pb.slug, WANT[i].slug) == 0);
        CHECK(strcmp(pb.detail, err.message) == 0);
        /* malformed JSON is about the document, not a field */
        CHECK(strcmp(pb.field, WANT[i].kind == SR_ERR_SYNTAX ? "" : "camera.fov") == 0);
    }
}

TEST(the_message_text_does_not_decide_the_type)
{
    /* words that a text-matching classifier would have taken for another type */
    sr_error err;
    sr_status st = sr_fail(&err, SR_ERR_RULE, "observer.r", "malformed JSON: observer.r must be in (0, 1] (got 5)");
    srv_problem pb;
    problem_from_sr(&pb, st, &err);
    CHECK(pb.status == 422 && strcmp(pb.slug, "invalid-scene") == 0);
    st = sr_fail(&err, SR_ERR_SYNTAX, "", "unknown field \"x\"");
    problem_from_sr(&pb, st, &err);
    CHECK(pb.status == 400 && strcmp(pb.slug, "malformed-json") == 0);
}

TEST(every_problem_type_has_one_status_and_one_title)
{
    for (int a = 0; a < PB_KINDS; a++) {
        const srv_problem_type *t = problem_type((srv_problem_kind)a);
        CHECK(t->slug && t->slug[0] && t->title && t->title[0]);
        CHECK(a == PB_CLIENT_GONE ? t->status == 0 : t->status >= 400 && t->status < 600);
        for (int b = a + 1; b < PB_KINDS; b++)
            CHECK(strcmp(t->slug, problem_type((srv_problem_kind)b)->slug) != 0);
        srv_problem pb;
        problem_set(&pb, (srv_problem_kind)a, "", "x");
        CHECK(pb.status == t->status && pb.slug == t->slug && pb.title == t->title);
    }
}

static json_t *problem_body(const srv_problem *pb)
{
    char *text = problem_json(pb, "/v1/render.png");
    json_t *j = text ? json_loads(text, 0, NULL) : NULL;
    free(text);
    return j;
}

TEST(a_range_error_on_a_field_answers_the_fields_declared_bounds)
{
    sr_scene s;
    sr_scene_defaults(&s);
    sr_error err;
    sr_status st = sr_scene_set(&s, "camera.fov", "500", &err);
    CHECK(st == SR_EINVAL && err.kind == SR_ERR_RANGE && err.has_bounds);
    CHECK(err.min == 0 && err.max == 179.9 && err.min_exclusive);
    srv_problem pb;
    problem_from_sr(&pb, st, &err);
    json_t *j = problem_body(&pb);
    CHECK(j != NULL);
    CHECK(strcmp(json_string_value(json_object_get(j, "type")), "urn:symray:problem:out-of-range") == 0);
    CHECK(strcmp(json_string_value(json_object_get(j, "field")), "camera.fov") == 0);
    CHECK(strcmp(json_string_value(json_object_get(j, "pointer")), "/camera/fov") == 0);
    CHECK(strcmp(json_string_value(json_object_get(j, "allowed")), "(0, 179.9]") == 0);
    CHECK(json_number_value(json_object_get(j, "maximum")) == 179.9);
    CHECK(json_is_true(json_object_get(j, "exclusive_minimum")));
    json_decref(j);
}

TEST(a_broken_rule_is_answered_with_the_rule_not_the_fields_range)
{
    sr_scene s;
    sr_scene_defaults(&s);
    s.observer.r = 0.5;
    sr_error err;
    sr_status st = sr_scene_validate(&s, &err);
    CHECK(err.kind == SR_ERR_RULE && strcmp(err.field, "observer.r") == 0);
    CHECK(strcmp(err.rule, "observer.r must be greater than rg = 1") == 0); /* the rule with its values */
    CHECK(strcmp(err.message, "observer.r must be greater than rg = 1 (got 0.5).") == 0);
    CHECK(strncmp(err.message, err.rule, strlen(err.rule)) == 0); /* the message states the rule, then the values */
    srv_problem pb;
    problem_from_sr(&pb, st, &err);
    json_t *j = problem_body(&pb);
    CHECK(strcmp(json_string_value(json_object_get(j, "type")), "urn:symray:problem:invalid-scene") == 0);
    CHECK(strcmp(json_string_value(json_object_get(j, "allowed")), "observer.r must be greater than rg = 1") == 0);
    CHECK(json_object_get(j, "maximum") == NULL); /* the row's own range is not the rule that broke */
    json_decref(j);
}

TEST(a_bound_that_depends_on_another_field_is_a_range_with_its_rule_and_bounds)
{
    sr_scene s;
    sr_scene_defaults(&s);
    s.camera.width = 64;
    s.camera.height = 36;
    s.crop.x = 70;
    s.crop.width = s.crop.height = 4;
    sr_error err;
    CHECK(sr_scene_validate(&s, &err) == SR_EINVAL);
    CHECK(err.kind == SR_ERR_RANGE && strcmp(err.field, "crop.x") == 0);
    CHECK(err.has_bounds && err.min == 0 && err.max == 63);
    CHECK(strcmp(err.rule, "crop.x must be in [0, camera.width - 1 = 63]") == 0);
}

TEST(sky_image_problems_state_the_servers_rule)
{
    sr_scene s;
    sr_scene_defaults(&s);
    sr_error err;
    sr_status st = sr_scene_set(&s, "sky.image", "../etc", &err);
    if (st == SR_OK)
        st = sr_scene_validate(&s, &err);
    CHECK(st == SR_EINVAL && err.kind == SR_ERR_RULE);
    srv_problem pb;
    problem_from_sr(&pb, st, &err);
    CHECK(strcmp(pb.allowed, SRV_SKY_IMAGE_RULE) == 0);
}

TEST(a_limit_problem_names_the_setting_and_its_value)
{
    srv_problem pb;
    problem_limit(&pb, PB_LIMIT_EXCEEDED, "camera.samples", "max-samples", 3, "camera.samples = 4");
    json_t *j = problem_body(&pb);
    CHECK(json_integer_value(json_object_get(j, "status")) == 422);
    json_t *limit = json_object_get(j, "limit");
    CHECK(strcmp(json_string_value(json_object_get(limit, "name")), "max-samples") == 0);
    CHECK(json_number_value(json_object_get(limit, "value")) == 3);
    CHECK(json_object_get(j, "allowed") == NULL); /* the limit, not the field's range */
    json_decref(j);
}

TEST(busy_and_draining_problems_carry_a_retry_after)
{
    srv_problem pb;
    problem_set(&pb, PB_BUSY, "", "x");
    CHECK(pb.retry_after > 0);
    problem_set(&pb, PB_DRAINING, "", "x");
    CHECK(pb.retry_after > 0);
    problem_set(&pb, PB_OUT_OF_RANGE, "", "x");
    CHECK(pb.retry_after == 0);
}

/* -------------------------------------------------------------- routes */

static const srv_route *route(const char *path, const char *method, char *param, char *allow, const char **pattern)
{
    return srv_route_resolve(path, method, param, allow, 160, pattern);
}

TEST(a_path_with_a_segment_matches_its_pattern_and_takes_the_segment)
{
    char param[SRV_PARAM_MAX], allow[160];
    const char *pattern;
    const srv_route *r = route("/v1/jobs/abc123", "GET", param, allow, &pattern);
    CHECK(r && strcmp(r->pattern, "/v1/jobs/{id}") == 0 && strcmp(r->method, "GET") == 0);
    CHECK(strcmp(param, "abc123") == 0);
    r = route("/v1/jobs/abc123", "DELETE", param, allow, &pattern);
    CHECK(r && strcmp(r->method, "DELETE") == 0);
    r = route("/v1/jobs/abc123/image.png", "GET", param, allow, &pattern);
    CHECK(r && strcmp(r->pattern, "/v1/jobs/{id}/image.png") == 0 && strcmp(param, "abc123") == 0);
}

TEST(an_empty_segment_matches_nothing)
{
    char param[SRV_PARAM_MAX], allow[160];
    const char *pattern;
    CHECK(route("/v1/jobs/", "GET", param, allow, &pattern) == NULL);
    CHECK(pattern == NULL);
}

TEST(a_known_path_with_another_method_is_a_405_listing_its_methods)
{
    char param[SRV_PARAM_MAX], allow[160];
    const char *pattern;
    CHECK(route("/v1/render.png", "POST", param, allow, &pattern) == NULL);
    CHECK(pattern && strcmp(pattern, "/v1/render.png") == 0);
    CHECK(strcmp(allow, "GET, HEAD, OPTIONS") == 0);
    CHECK(route("/v1/skies/name", "PATCH", param, allow, &pattern) == NULL);
    CHECK(strstr(allow, "PUT") && strstr(allow, "DELETE") && strstr(allow, "GET"));
}

TEST(head_is_answered_by_the_get_route)
{
    char param[SRV_PARAM_MAX], allow[160];
    const char *pattern;
    const srv_route *r = route("/healthz", "HEAD", param, allow, &pattern);
    CHECK(r && strcmp(r->method, "GET") == 0);
}

TEST(paths_outside_v1_fall_back_to_static_files_and_unknown_v1_paths_are_404)
{
    char param[SRV_PARAM_MAX], allow[160];
    const char *pattern;
    const srv_route *r = route("/index.html", "GET", param, allow, &pattern);
    CHECK(r && pattern && strcmp(pattern, "/*") == 0);
    CHECK(route("/index.html", "POST", param, allow, &pattern) == NULL && strcmp(allow, "GET, HEAD, OPTIONS") == 0);
    CHECK(route("/v1/nothing-here", "GET", param, allow, &pattern) == NULL && pattern == NULL);
    CHECK(route("/v1", "GET", param, allow, &pattern) == NULL && pattern == NULL);
}

TEST(every_route_row_is_complete)
{
    for (size_t i = 0; i < srv_route_count(); i++) {
        const srv_route *r = srv_route_at(i);
        CHECK(r->method && r->pattern && r->handler && r->summary && r->success >= 200 && r->success < 300);
        if (r->body == BODY_JSON)
            CHECK(r->body_schema != NULL);
    }
}

/* ------------------------------------------------------------ settings */

static int parse(srv_config *c, sr_error *err, int argc, char **argv)
{
    int help, version;
    srv_config_defaults(c);
    return srv_config_parse(c, argc, argv, &help, &version, err);
}

TEST(settings_take_space_and_equals_forms_and_keep_defaults_for_the_rest)
{
    srv_config c;
    sr_error err;
    char *argv[] = {"--port", "9000", "--max-cost=1e9", "--bind=0.0.0.0"};
    CHECK(parse(&c, &err, 4, argv) == 0);
    CHECK(c.port == 9000 && c.max_cost == 1e9 && strcmp(c.bind, "0.0.0.0") == 0);
    srv_config d;
    srv_config_defaults(&d);
    CHECK(c.deadline == d.deadline && c.max_pixels == d.max_pixels);
    CHECK(srv_setting_find("port")->def == 8080);
}

TEST(a_bad_setting_names_the_flag_and_its_bounds)
{
    srv_config c;
    sr_error err;
    char *big[] = {"--port", "70000"};
    CHECK(parse(&c, &err, 2, big) == -1);
    CHECK(err.kind == SR_ERR_RANGE && strcmp(err.field, "--port") == 0);
    CHECK(strstr(err.message, "65535") != NULL);
    char *frac[] = {"--slots=1.5"};
    CHECK(parse(&c, &err, 1, frac) == -1 && strcmp(err.field, "--slots") == 0);
    char *unknown[] = {"--no-such-flag", "1"};
    CHECK(parse(&c, &err, 2, unknown) == -1 && err.kind == SR_ERR_UNKNOWN_FIELD);
    char *missing[] = {"--port"};
    CHECK(parse(&c, &err, 1, missing) == -1 && err.kind == SR_ERR_TYPE);
    char *positional[] = {"serve-this"};
    CHECK(parse(&c, &err, 1, positional) == -1);
}

TEST(help_and_version_are_answered_before_other_flags_are_checked)
{
    srv_config c;
    sr_error err;
    int help, version;
    char *argv[] = {"--port", "1", "--help", "--port", "bad"};
    srv_config_defaults(&c);
    CHECK(srv_config_parse(&c, 5, argv, &help, &version, &err) == 1 && help == 1);
}

int main(void)
{
    RUN(every_error_kind_maps_to_its_documented_status_and_type);
    RUN(the_message_text_does_not_decide_the_type);
    RUN(every_problem_type_has_one_status_and_one_title);
    RUN(a_range_error_on_a_field_answers_the_fields_declared_bounds);
    RUN(a_broken_rule_is_answered_with_the_rule_not_the_fields_range);
    RUN(a_bound_that_depends_on_another_field_is_a_range_with_its_rule_and_bounds);
    RUN(sky_image_problems_state_the_servers_rule);
    RUN(a_limit_problem_names_the_setting_and_its_value);
    RUN(busy_and_draining_problems_carry_a_retry_after);
    RUN(a_path_with_a_segment_matches_its_pattern_and_takes_the_segment);
    RUN(an_empty_segment_matches_nothing);
    RUN(a_known_path_with_another_method_is_a_405_listing_its_methods);
    RUN(head_is_answered_by_the_get_route);
    RUN(paths_outside_v1_fall_back_to_static_files_and_unknown_v1_paths_are_404);
    RUN(every_route_row_is_complete);
    RUN(settings_take_space_and_equals_forms_and_keep_defaults_for_the_rest);
    RUN(a_bad_setting_names_the_flag_and_its_bounds);
    RUN(help_and_version_are_answered_before_other_flags_are_checked);
    return CHECK_EXIT();
}
