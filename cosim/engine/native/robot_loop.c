/*
 * robot_loop.c: the dynamic robot walk's stepping loop (cosim/engine/robot_loop.py prepares it).
 *
 * Per step the sequence of walk_dynamic's Python loop (cosim/hexapod/dynamic_walk.py): read the FMU's
 * outputs; the posture loop's PI update (cosim/hexapod/posture.py PostureLoop.update) and its shift of
 * the foot targets (foot_shift); the feet from q by the leg's DH chain (feet_in_leg_frames); the six
 * legs' law (cosim_laws[kind], any law of cosim.tables.LAWS); then write the 18 commands and step the FMU. The arithmetic is
 * numpy's, operation for operation in the same order (numpy's float64 sin and cos are the C library's
 * here: tests/test_robot_dynamic.py compares the two loops' results).
 */
#include <math.h>
#include <string.h>

#include "robot_loop.h"

static int64_t fail(cosim_status *st, int64_t code, int64_t j, int64_t function, int64_t fmi_status, double value)
{
    st->code = code;
    st->instance = 0;
    st->k = j;
    st->function = function;
    st->fmi_status = fmi_status;
    st->value = value;
    return code;
}

/* The commands u (18) and diagnostics d (6 x COSIM_N_DIAG) at the plan's point k for the outputs y; nonzero
 * (the leg's index + 1) when a leg's law stops the run. */
static int command_at(cosim_robot *r, int64_t k, const double *y, double u[18], double *d)
{
    const double *p = r->posture;
    if (p[POSTURE_ON] != 0.0) {
        const double *planned = r->body_plan + k * r->body_stride;
        double kih = p[POSTURE_KI] * r->h;
        for (int m = 0; m < 3; m++) {
            double e = planned[m] - y[r->iz[m]];
            r->integral[m] += kih * e;
            r->correction[m] = p[POSTURE_KP] * e + r->integral[m];
        }
    }
    int64_t n = r->n_points;
    for (int i = 0; i < COSIM_ROBOT_LEGS; i++) {
        int64_t at = (i * n + k) * 3;
        double shift = 0.0;
        if (p[POSTURE_ON] != 0.0) {
            const double *fb = r->feet_body + at;
            shift = -(r->correction[0] + r->correction[1] * fb[1] - r->correction[2] * fb[0]);
        }
        /* Every law's vector starts with the leg's lengths (cosim.tables.NativeLaw). */
        const double *law = r->params + i * cosim_law_n_params[r->kind];
        double L1 = law[0], L2 = law[1], L3 = law[2];
        double q[3] = {y[r->iq[3 * i]], y[r->iq[3 * i + 1]], y[r->iq[3 * i + 2]]};
        double a2 = q[2] + q[1];
        double c0 = cos(q[0]), c1 = cos(q[1]), c2 = cos(a2);
        double s0 = sin(q[0]), s1 = sin(q[1]), s2 = sin(a2);
        double reach = L1 + L2 * c1 + L3 * c2;
        double x[3] = {reach * c0, reach * s0, -(L2 * s1 + L3 * s2)};
        double *target = r->targets + at;
        const double *plan = r->foot_plan + at;
        target[0] = plan[0];
        target[1] = plan[1];
        target[2] = plan[2] + shift;
        if (cosim_laws[r->kind](q, x, target, r->foot_velocity + at, law, r->state + i * COSIM_LAW_STATE, u + 3 * i,
                                d + i * COSIM_N_DIAG))
            return i + 1;
    }
    return 0;
}

int64_t cosim_robot_run(cosim_robot *r, int64_t j_begin, int64_t j_end, cosim_status *st)
{
    int64_t n_steps = r->n_settle + r->n_points;
    fail(st, COSIM_OK, j_begin, FN_NONE, 0, 0.0);
    if (r->n_points < 1 || r->n_settle < 0 || r->n_out < 1 || j_begin < 0 || r->kind < 0 || r->kind >= COSIM_N_LAWS)
        return fail(st, COSIM_BAD_PLAN, j_begin, FN_NONE, 0, 0.0);
    if (j_end > n_steps)
        j_end = n_steps;
    size_t m = (size_t)r->n_out;
    double u[18], settle_diag[COSIM_ROBOT_LEGS * COSIM_N_DIAG];
    for (int64_t j = j_begin; j < j_end; j++) {
        int settling = j < r->n_settle;
        int64_t k = settling ? 0 : j - r->n_settle;
        if (j == r->n_settle)  /* the walk's laws start afresh after the settling's, as in the Python loop */
            memset(r->state, 0, sizeof r->state);
        double *y = settling ? r->scratch : r->Y + k * r->n_out;
        fmi3Status s = r->get(r->instance, r->out_refs, m, y, m);
        if (s > fmi3Warning)
            return fail(st, COSIM_FMI_ERROR, j, FN_GET_FLOAT64, s, 0.0);
        if (j > 0)
            for (size_t c = 0; c < m; c++)
                if (!isfinite(y[c]))
                    return fail(st, COSIM_NON_FINITE, j, FN_NONE, 0, y[c]);
        double *d = settling ? settle_diag : r->D + k * COSIM_ROBOT_LEGS * COSIM_N_DIAG;
        int stopped = command_at(r, k, y, u, d);
        if (stopped) {
            fail(st, COSIM_SINGULAR, j, FN_NONE, 0, d[(stopped - 1) * COSIM_N_DIAG]);
            st->instance = stopped - 1;  /* the leg whose law stopped */
            return COSIM_SINGULAR;
        }
        if (!settling) {
            for (int i = 0; i < COSIM_ROBOT_LEGS; i++)
                memcpy(r->U + (i * r->n_points + k) * 3, u + 3 * i, 3 * sizeof(double));
            memcpy(r->corrections + 3 * k, r->correction, 3 * sizeof(double));
            if (k == r->n_points - 1)
                break;
        }
        s = r->set(r->instance, r->cmd_refs, 18, u, 18);
        if (s > fmi3Warning)
            return fail(st, COSIM_FMI_ERROR, j, FN_SET_FLOAT64, s, 0.0);
        fmi3Boolean event = fmi3False, terminate = fmi3False, early = fmi3False;
        fmi3Float64 last = r->t;
        s = r->do_step(r->instance, r->t, r->h, fmi3True, &event, &terminate, &early, &last);
        if (s > fmi3Warning)
            return fail(st, COSIM_FMI_ERROR, j, FN_DO_STEP, s, last);
        if (terminate)
            return fail(st, COSIM_TERMINATE, j, FN_DO_STEP, s, last);
        r->t += r->h;
    }
    st->k = j_end;
    return COSIM_OK;
}
