/*
 * c_loop: the co-simulation master's closed loop written in C, as the
 * hardware limit the Python master is compared with (make bench).
 *
 * It dlopens the FMU's binary, instantiates it for Co-Simulation through the
 * FMI 3 C API and runs, per communication step k (t_k = k h, never
 * accumulated), exactly what cosim/engine/master.py does with the default open-loop
 * controller (cosim/control/, InverseJacobianController):
 *
 *   y = fmi3GetFloat64(outputs)          q = y[0..2], foot = y[3..5], ...
 *   Y[k] = y                             results kept in a preallocated array
 *   Jv = J_v(q)                          closed form (cosim/leg/kinematics.py)
 *   det = det(Jv) by LU with partial pivoting, normalised by L2 L3 (L1+L2+L3);
 *       |det| < tol, a sign change or a non-finite value stops the run
 *   U[k] = solve(Jv, v_des[k] + K (p_des[k] - foot))   LU with partial pivoting
 *       (as LAPACK dgesv); K = 0 is the open-loop controller
 *   fmi3SetFloat64(commands, U[k]); fmi3DoStep(t_k, h)
 *
 * The desired path, (n+1) rows of (p_des [m], v_des [m/s]) as float64,
 * row-major, comes from a file written by bench/run_bench.py, so the path is
 * the master's own.
 *
 * Usage (one argument each, all required; value references as comma lists):
 *   c_loop SO TOKEN RESOURCE_DIR N_STEPS STEP PATH_FILE OUT_VRS IN_VRS
 *          START_VRS START_VALUES L1,L2,L3 SINGULAR_TOL GAIN_K REPEATS
 *
 * Output (stdout, one line each, "key value ..."):
 *   loop_s <seconds>             per repeat: wall time of the N-step loop only
 *   total_s <seconds>            per repeat: instantiate + initialise + loop + free
 *   final <y_0> ... <y_m-1>      outputs at t_N of the last repeat (%.17g)
 *   u_last <u_0> <u_1> <u_2>     command at t_N of the last repeat
 * Errors: one line on stderr, exit status 2.
 */

#define _POSIX_C_SOURCE 200809L

#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi3FunctionTypes.h"

#define MAX_VARS 256

static void die(const char *what, const char *detail)
{
    fprintf(stderr, "c_loop: error: %s%s%s\n", what, detail ? ": " : "", detail ? detail : "");
    exit(2);
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static size_t parse_list(const char *text, double *out, size_t max, const char *what)
{
    size_t n = 0;
    const char *p = text;
    if (*p == '\0')
        return 0;
    while (*p) {
        char *end;
        double v = strtod(p, &end);
        if (end == p || n == max)
            die("bad number list for", what);
        out[n++] = v;
        p = end;
        if (*p == ',')
            p++;
        else if (*p != '\0')
            die("bad separator in list for", what);
    }
    return n;
}

static void *sym(void *lib, const char *name)
{
    void *f = dlsym(lib, name);
    if (!f)
        die("FMU binary lacks", name);
    return f;
}

static void log_message(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    (void)env;
    if (status >= fmi3Warning)
        fprintf(stderr, "c_loop: FMU [%s] %s\n", category ? category : "", message ? message : "");
}

/* Solve A x = b (3x3, row-major) by LU with partial pivoting; return det(A). */
static double lu_solve3(const double A_in[9], const double b_in[3], double x[3])
{
    double A[9], b[3];
    double det = 1.0;
    memcpy(A, A_in, sizeof A);
    memcpy(b, b_in, sizeof b);
    for (int c = 0; c < 3; c++) {
        int p = c;
        for (int r = c + 1; r < 3; r++)
            if (fabs(A[3 * r + c]) > fabs(A[3 * p + c]))
                p = r;
        if (p != c) {
            for (int j = 0; j < 3; j++) {
                double t = A[3 * c + j];
                A[3 * c + j] = A[3 * p + j];
                A[3 * p + j] = t;
            }
            double t = b[c];
            b[c] = b[p];
            b[p] = t;
            det = -det;
        }
        double piv = A[3 * c + c];
        det *= piv;
        if (piv == 0.0)
            continue;
        for (int r = c + 1; r < 3; r++) {
            double f = A[3 * r + c] / piv;
            for (int j = c; j < 3; j++)
                A[3 * r + j] -= f * A[3 * c + j];
            b[r] -= f * b[c];
        }
    }
    for (int r = 2; r >= 0; r--) {
        double s = b[r];
        for (int j = r + 1; j < 3; j++)
            s -= A[3 * r + j] * x[j];
        x[r] = s / A[3 * r + r];
    }
    return det;
}

int main(int argc, char **argv)
{
    if (argc != 15) {
        fprintf(stderr, "c_loop: error: expected 14 arguments, got %d (see the comment at the top of bench/c_loop.c)\n",
                argc - 1);
        return 2;
    }
    const char *so_path = argv[1], *token = argv[2], *resources = argv[3];
    long n = strtol(argv[4], NULL, 10);
    double h = strtod(argv[5], NULL);
    const char *path_file = argv[6];
    double tmp[MAX_VARS], lengths[3], start_vals[MAX_VARS];
    fmi3ValueReference out_vr[MAX_VARS], in_vr[3], start_vr[MAX_VARS];
    size_t m = parse_list(argv[7], tmp, MAX_VARS, "OUT_VRS");
    for (size_t i = 0; i < m; i++)
        out_vr[i] = (fmi3ValueReference)tmp[i];
    if (parse_list(argv[8], tmp, 3, "IN_VRS") != 3)
        die("IN_VRS must list 3 value references", NULL);
    for (int i = 0; i < 3; i++)
        in_vr[i] = (fmi3ValueReference)tmp[i];
    size_t ns = parse_list(argv[9], tmp, MAX_VARS, "START_VRS");
    for (size_t i = 0; i < ns; i++)
        start_vr[i] = (fmi3ValueReference)tmp[i];
    if (parse_list(argv[10], start_vals, MAX_VARS, "START_VALUES") != ns)
        die("START_VRS and START_VALUES differ in length", NULL);
    if (parse_list(argv[11], lengths, 3, "lengths") != 3)
        die("lengths must be three numbers L1,L2,L3 in m", NULL);
    double tol = strtod(argv[12], NULL);
    double gain = strtod(argv[13], NULL);
    long repeats = strtol(argv[14], NULL, 10);
    if (n < 1 || !(h > 0) || m < 6 || repeats < 1)
        die("need N_STEPS >= 1, STEP > 0, at least 6 outputs and REPEATS >= 1", NULL);

    double *path = malloc(sizeof(double) * 6 * (size_t)(n + 1));
    double *Y = malloc(sizeof(double) * m * (size_t)(n + 1));
    double *U = malloc(sizeof(double) * 3 * (size_t)(n + 1));
    if (!path || !Y || !U)
        die("out of memory", NULL);
    FILE *f = fopen(path_file, "rb");
    if (!f || fread(path, sizeof(double), 6 * (size_t)(n + 1), f) != 6 * (size_t)(n + 1))
        die("cannot read (n+1) x 6 desired positions and velocities from", path_file);
    fclose(f);

    void *lib = dlopen(so_path, RTLD_NOW | RTLD_LOCAL);
    if (!lib)
        die("cannot dlopen the FMU binary", dlerror());
    fmi3InstantiateCoSimulationTYPE *instantiate = sym(lib, "fmi3InstantiateCoSimulation");
    fmi3EnterInitializationModeTYPE *enter_init = sym(lib, "fmi3EnterInitializationMode");
    fmi3ExitInitializationModeTYPE *exit_init = sym(lib, "fmi3ExitInitializationMode");
    fmi3GetFloat64TYPE *get = sym(lib, "fmi3GetFloat64");
    fmi3SetFloat64TYPE *set = sym(lib, "fmi3SetFloat64");
    fmi3DoStepTYPE *do_step = sym(lib, "fmi3DoStep");
    fmi3TerminateTYPE *terminate = sym(lib, "fmi3Terminate");
    fmi3FreeInstanceTYPE *free_instance = sym(lib, "fmi3FreeInstance");

    const double L1 = lengths[0], L2 = lengths[1], L3 = lengths[2];
    const double det_scale = L2 * L3 * (L1 + L2 + L3);
    double y[MAX_VARS];

    for (long rep = 0; rep < repeats; rep++) {
        double t_total = now_s();
        fmi3Instance inst = instantiate("leg", token, resources, fmi3False, fmi3False, fmi3False, fmi3False,
                                        NULL, 0, NULL, log_message, NULL);
        if (!inst)
            die("fmi3InstantiateCoSimulation failed", NULL);
        if (ns && set(inst, start_vr, ns, start_vals, ns) > fmi3Warning)
            die("fmi3SetFloat64 of the start values failed", NULL);
        if (enter_init(inst, fmi3False, 0.0, 0.0, fmi3False, 0.0) > fmi3Warning || exit_init(inst) > fmi3Warning)
            die("initialisation failed", NULL);
        if (get(inst, out_vr, m, y, m) > fmi3Warning)
            die("fmi3GetFloat64 failed", NULL);

        double last_sign = 0.0;
        double t_loop = now_s();
        for (long k = 0; k <= n; k++) {
            memcpy(Y + (size_t)k * m, y, sizeof(double) * m);
            double s1 = sin(y[0]), c1 = cos(y[0]);
            double s2 = sin(y[1]), c2 = cos(y[1]);
            double s23 = sin(y[1] + y[2]), c23 = cos(y[1] + y[2]);
            double reach = L1 + L3 * c23 + L2 * c2;
            double height = L3 * s23 + L2 * s2;
            double J[9] = {-s1 * reach, -c1 * height, -L3 * s23 * c1,
                           c1 * reach, -s1 * height, -L3 * s23 * s1,
                           0.0, -L3 * c23 - L2 * c2, -L3 * c23};
            double *u = U + 3 * (size_t)k;
            const double *pd = path + 6 * (size_t)k;
            double v[3] = {pd[3], pd[4], pd[5]};
            if (gain != 0.0)
                for (int i = 0; i < 3; i++)
                    v[i] += gain * (pd[i] - y[3 + i]);
            double det = lu_solve3(J, v, u) / det_scale;
            double sign = (det > 0) - (det < 0);
            if (fabs(det) < tol || (last_sign != 0.0 && sign != last_sign) || !isfinite(det)) {
                fprintf(stderr, "c_loop: error: singular configuration at t = %.3f s (normalised det %.2e)\n",
                        (double)k * h, det);
                return 2;
            }
            last_sign = sign;
            if (k == n)
                break;
            fmi3Boolean event, term, early;
            fmi3Float64 last;
            if (set(inst, in_vr, 3, u, 3) > fmi3Warning)
                die("fmi3SetFloat64 failed", NULL);
            if (do_step(inst, (double)k * h, h, fmi3True, &event, &term, &early, &last) > fmi3Warning || term)
                die("fmi3DoStep failed or asked to terminate", NULL);
            if (get(inst, out_vr, m, y, m) > fmi3Warning)
                die("fmi3GetFloat64 failed", NULL);
            for (size_t i = 0; i < m; i++)
                if (!isfinite(y[i]))
                    die("the FMU returned non-finite outputs", NULL);
        }
        t_loop = now_s() - t_loop;
        terminate(inst);
        free_instance(inst);
        t_total = now_s() - t_total;
        printf("loop_s %.9f\ntotal_s %.9f\n", t_loop, t_total);
    }
    printf("final");
    for (size_t i = 0; i < m; i++)
        printf(" %.17g", Y[(size_t)n * m + i]);
    printf("\nu_last %.17g %.17g %.17g\n", U[3 * n], U[3 * n + 1], U[3 * n + 2]);
    dlclose(lib);
    free(path);
    free(Y);
    free(U);
    return 0;
}
