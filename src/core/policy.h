/* policy.h — private to src/core: the constants of the step rules and of
 * the weak-field tail, shared by the code that applies them (step_control.h:
 * the hybrid zone and the adaptive error order; tracer.c: the tail) and the
 * cost estimate (estimate.c), which predicts from them. One owner: change a
 * zone here and both follow. docs/physics.md, "The ray loop".
 */
#ifndef SR_POLICY_H
#define SR_POLICY_H

/* hybrid: the step is tau inside SR_HYBRID_NEAR rg, grows like r^(3/2)
 * from there to SR_HYBRID_FAR rg and like r beyond. Far from the hole a ray
 * is nearly straight and nearly radial, so its angle changes little in a
 * step and the step can outgrow r: on issue 16's camera (bench/gyoto_ray.sh)
 * kahanli8-grouped needs 116 steps a ray where growing like r from 4 rg
 * took 761, for the same error. Beyond SR_HYBRID_FAR the step stays a fixed
 * share of r, (tau / 4) sqrt(FAR / NEAR): 0.13 r at the default tau. Every
 * ray crosses that zone, so its share sets the error every ray carries: with
 * FAR 100 (0.19 r) the camera's median error was 9.7e-12 rad, with 50 it is
 * 1.2e-12 for 4 % more steps (`ray_maps time`). */
#define SR_HYBRID_NEAR 4.0
#define SR_HYBRID_FAR 50.0
/* Only methods of order 6 and up outgrow r: a 4th-order method's error in
 * a step of a given share of r is far larger, and with the faster growth
 * s4, rk4 and gl4 lost up to 50 of 120 rays of a nearly flat hole (rg 1e-6:
 * the eye 2e7 rg out, rays far from radial) to errors beyond their accuracy
 * at rg = 1 (test_hardcases). */
#define SR_HYBRID_OUTGROW_ORDER 6
#define sr_hybrid_outgrows(method) ((method)->order >= SR_HYBRID_OUTGROW_ORDER)
/* Sky at infinity: integrate until the ray is outgoing beyond
 * max(SR_TAIL_K * b, SR_TAIL_MIN_R * rg), then add the weak-field tail. */
#define SR_TAIL_K 10.0
#define SR_TAIL_MIN_R 20.0
/* Adaptive (dopri5): the local error estimate of the 5(4) pair is O(h^5), so
 * the controller scales a step by err^(-1/5) and a ray's steps go as
 * tolerance^(-1/5). */
#define SR_ADAPTIVE_ERROR_ORDER 5

#endif
