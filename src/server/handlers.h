/* handlers.h — one short function per route (routes.c's table), each
 * calling the io request path or a daemon module and answering with a
 * reply_* helper. */
#ifndef SR_SERVER_HANDLERS_H
#define SR_SERVER_HANDLERS_H

#include "http.h"

enum MHD_Result h_healthz(srv_request *r);
enum MHD_Result h_readyz(srv_request *r);
enum MHD_Result h_metrics(srv_request *r);
enum MHD_Result h_openapi(srv_request *r);
enum MHD_Result h_version(srv_request *r);
enum MHD_Result h_integrators(srv_request *r);
enum MHD_Result h_skies(srv_request *r);
enum MHD_Result h_sky_get(srv_request *r);
enum MHD_Result h_sky_put(srv_request *r);
int h_sky_put_check(const srv_request *r, srv_problem *pb); /* storage on, name valid: before the upload */
enum MHD_Result h_sky_delete(srv_request *r);
enum MHD_Result h_render_get(srv_request *r);
enum MHD_Result h_render_post(srv_request *r);
enum MHD_Result h_animation_get(srv_request *r);
enum MHD_Result h_job_frame(srv_request *r);
enum MHD_Result h_trace(srv_request *r);
enum MHD_Result h_estimate_get(srv_request *r);
enum MHD_Result h_estimate_post(srv_request *r);
enum MHD_Result h_job_post(srv_request *r);
enum MHD_Result h_job_get(srv_request *r);
enum MHD_Result h_job_delete(srv_request *r);
enum MHD_Result h_job_image(srv_request *r);
enum MHD_Result h_static(srv_request *r);

#endif
