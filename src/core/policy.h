/* policy.h — private to src/core: the constants of the step rules and of
 * the weak-field tail, shared by the code that applies them (step_control.h:
 * the hybrid zone and the adaptive error order; tracer.c: the tail) and the
 * cost estimate (estimate.c), which predicts from them. One owner: change a
 * zone here and both follow. docs/physics.md, "The ray loop".
 */
#ifndef SR_POLICY_H
#define SR_POLICY_H

/* hybrid: the step is tau inside SR_HYBRID_NEAR rg and grows like r beyond. */
#define SR_HYBRID_NEAR 4.0
/* Sky at infinity: integrate until the ray is outgoing beyond
 * max(SR_TAIL_K * b, SR_TAIL_MIN_R * rg), then add the weak-field tail. */
#define SR_TAIL_K 10.0
#define SR_TAIL_MIN_R 20.0
/* Adaptive (dopri5): the local error estimate of the 5(4) pair is O(h^5), so
 * the controller scales a step by err^(-1/5) and a ray's steps go as
 * tolerance^(-1/5). */
#define SR_ADAPTIVE_ERROR_ORDER 5

#endif
