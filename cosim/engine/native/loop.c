/*
 * loop.c: the co-simulation master's stepping loop, in C, for many FMU
 * instances at once (cosim/engine/compiled.py, run_loop, prepares the instances).
 *
 * The same sequence as the Python master (cosim/engine/master.py) per
 * communication point t_k = k h (k h, never accumulated): read every
 * instance's outputs, compute every instance's command, then (k < n) write
 * the commands and scheduled inputs and step every instance by h. The FMU
 * functions are the FMU binary's own (fmi3GetFloat64, fmi3SetFloat64,
 * fmi3DoStep), called through the pointers fmpy resolved.
 */
#include <math.h>
#include <string.h>

#include "cosim_native.h"

int cosim_abi_version(void) { return COSIM_ABI_VERSION; }

static int64_t fail(cosim_status *st, int64_t code, int64_t i, int64_t k, int64_t function, int64_t fmi_status,
                    double value)
{
    st->code = code;
    st->instance = i;
    st->k = k;
    st->function = function;
    st->fmi_status = fmi_status;
    st->value = value;
    return code;
}

int64_t cosim_run(int64_t k_begin, int64_t k_end, int64_t n, double h, cosim_instance *inst, int64_t n_inst,
                  cosim_status *st)
{
    fail(st, COSIM_OK, -1, k_begin, FN_NONE, 0, 0.0);
    for (int64_t i = 0; i < n_inst; i++)
        if (inst[i].kind < 0 || inst[i].kind >= COSIM_N_LAWS || inst[i].n_out < 6 || inst[i].n_sched < 0)
            return fail(st, COSIM_BAD_PLAN, i, k_begin, FN_NONE, 0, 0.0);
    if (k_end > n + 1)
        k_end = n + 1;
    for (int64_t k = k_begin; k < k_end; k++) {
        for (int64_t i = 0; i < n_inst; i++) {
            cosim_instance *c = inst + i;
            double *y = c->Y + k * c->y_stride;
            size_t m = (size_t)c->n_out;
            fmi3Status s = c->get(c->instance, c->out_refs, m, y, m);
            if (s > fmi3Warning)
                return fail(st, COSIM_FMI_ERROR, i, k, FN_GET_FLOAT64, s, 0.0);
            if (k > 0)
                for (size_t j = 0; j < m; j++)
                    if (!isfinite(y[j]))
                        return fail(st, COSIM_NON_FINITE, i, k, FN_NONE, 0, y[j]);
        }
        for (int64_t i = 0; i < n_inst; i++) {
            cosim_instance *c = inst + i;
            const double *y = c->Y + k * c->y_stride;
            double *u = c->U + k * c->u_stride, *dg = c->D + k * c->d_stride;
            const double *v = c->v_des + k * c->v_stride;
            if (cosim_laws[c->kind](y, y + 3, c->p_des + k * c->p_stride, v, c->params, c->state, u, dg))
                return fail(st, COSIM_SINGULAR, i, k, FN_NONE, 0, dg[0]);
        }
        if (k == n)
            break;
        double t = (double)k * h;
        for (int64_t i = 0; i < n_inst; i++) {
            cosim_instance *c = inst + i;
            size_t m = 3 + (size_t)c->n_sched;
            double *buf = c->in_buffer;
            memcpy(buf, c->U + k * c->u_stride, 3 * sizeof(double));
            if (c->n_sched)
                memcpy(buf + 3, c->S + k * c->s_stride, (size_t)c->n_sched * sizeof(double));
            fmi3Status s = c->set(c->instance, c->in_refs, m, buf, m);
            if (s > fmi3Warning)
                return fail(st, COSIM_FMI_ERROR, i, k, FN_SET_FLOAT64, s, 0.0);
        }
        for (int64_t i = 0; i < n_inst; i++) {
            cosim_instance *c = inst + i;
            fmi3Boolean event = fmi3False, terminate = fmi3False, early = fmi3False;
            fmi3Float64 last = t;
            fmi3Status s = c->do_step(c->instance, t, h, fmi3True, &event, &terminate, &early, &last);
            if (s > fmi3Warning)
                return fail(st, COSIM_FMI_ERROR, i, k, FN_DO_STEP, s, last);
            if (terminate)
                return fail(st, COSIM_TERMINATE, i, k, FN_DO_STEP, s, last);
        }
    }
    st->k = k_end;
    return COSIM_OK;
}
