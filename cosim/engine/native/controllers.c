/*
 * controllers.c: the open and the closed controller's command, in C.
 *
 * A port of cosim/control/ (ResolvedRateController.__call__ and
 * _stop_on_limits, InverseJacobianController) and of
 * cosim/leg/kinematics.py linear_jacobian_factors, operation for operation in
 * the same order, so the results are those of the Python reference to
 * rounding (built with -ffp-contract=off: no fused multiply-adds, which
 * Python does not do). Python's min(a, b) keeps a unless b < a and max(a, b)
 * keeps a unless b > a; the helpers below do the same, NaN included.
 */
#include <math.h>

#include "cosim_native.h"

static double py_min(double a, double b) { return b < a ? b : a; }
static double py_max(double a, double b) { return b > a ? b : a; }

/* J_v = R(theta_1) B; see kinematics.linear_jacobian_factors. */
static void jacobian_factors(const double q[3], double L1, double L2, double L3, double *c1, double *s1,
                             double *reach, double *a, double *b, double *c, double *d)
{
    double t1 = q[0], t2 = q[1], t3 = q[2];
    double s2 = sin(t2), c2 = cos(t2);
    double s23 = sin(t2 + t3), c23 = cos(t2 + t3);
    *reach = L1 + L3 * c23 + L2 * c2;
    double height = L3 * s23 + L2 * s2;
    *c1 = cos(t1);
    *s1 = sin(t1);
    *a = -height;
    *b = -L3 * s23;
    *c = -L3 * c23 - L2 * c2;
    *d = -L3 * c23;
}

/* controller._smallest_singular_value_2x2 */
static double smallest_singular_value_2x2(double a, double b, double c, double d, double det)
{
    double sigma_max = 0.5 * (hypot(a + d, c - b) + hypot(a - d, c + b));
    return sigma_max > 0.0 ? fabs(det) / sigma_max : 0.0;
}

static double dot3(const double u[3], const double w[3]) { return u[0] * w[0] + u[1] * w[1] + u[2] * w[2]; }

/* ResolvedRateController._stop_on_limits: returns the number of joints blocked. */
static int stop_on_limits(const double q[3], double qd[3], const double w[3], const double columns[3][3],
                          double mu, double h, const double lo[3], const double hi[3])
{
    int blocked[3] = {0, 0, 0};
    for (int round = 0; round < 3; round++) {
        int crossing[3], any = 0;
        for (int i = 0; i < 3; i++) {
            double next = q[i] + h * qd[i];
            crossing[i] = !blocked[i] && ((next > hi[i] && qd[i] > 0.0) || (next < lo[i] && qd[i] < 0.0));
            any |= crossing[i];
        }
        if (!any)
            break;
        for (int i = 0; i < 3; i++)
            if (crossing[i])
                blocked[i] = 1;
        int stopped[3], free_[3], n_stopped = 0, n_free = 0;
        for (int i = 0; i < 3; i++) {
            if (blocked[i])
                stopped[n_stopped++] = i;
            else
                free_[n_free++] = i;
        }
        for (int j = 0; j < n_stopped; j++) {
            int i = stopped[j];
            qd[i] = (py_min(py_max(q[i] + h * qd[i], lo[i]), hi[i]) - q[i]) / h;
        }
        if (n_free) {
            double rest[3];
            for (int k = 0; k < 3; k++) {
                double s = 0.0;  /* Python's sum() starts from 0 */
                for (int j = 0; j < n_stopped; j++)
                    s += columns[stopped[j]][k] * qd[stopped[j]];
                rest[k] = w[k] - s;
            }
            double m = mu + 1e-30;
            /* controller._regularised_least_squares */
            if (n_free == 1) {
                const double *u = columns[free_[0]];
                qd[free_[0]] = dot3(u, rest) / (dot3(u, u) + m);
            } else {
                const double *u = columns[free_[0]], *v = columns[free_[1]];
                double guu = dot3(u, u) + m, gww = dot3(v, v) + m, guw = dot3(u, v);
                double bu = dot3(u, rest), bw = dot3(v, rest);
                double det = guu * gww - guw * guw;
                double x0 = (gww * bu - guw * bw) / det, x1 = (guu * bw - guw * bu) / det;
                qd[free_[0]] = x0;
                qd[free_[1]] = x1;
            }
        }
    }
    return blocked[0] + blocked[1] + blocked[2];
}

void cosim_closed_command(const double q[3], const double x[3], const double x_d[3], const double xdot_d[3],
                          const double *p, double qdot[3], double diag[COSIM_N_DIAG])
{
    double c1, s1, reach, a, b, c, d;
    jacobian_factors(q, p[CLOSED_L1], p[CLOSED_L2], p[CLOSED_L3], &c1, &s1, &reach, &a, &b, &c, &d);
    const double *g = p + CLOSED_GAIN;
    double vx = xdot_d[0] + g[0] * (x_d[0] - x[0]);
    double vy = xdot_d[1] + g[1] * (x_d[1] - x[1]);
    double vz = xdot_d[2] + g[2] * (x_d[2] - x[2]);
    double wt = c1 * vy - s1 * vx, wr = c1 * vx + s1 * vy, wz = vz;

    double det_a = a * d - b * c;
    double sigma_min = py_min(fabs(reach), smallest_singular_value_2x2(a, b, c, d, det_a));
    double sigma_0 = p[CLOSED_SIGMA_0];
    double lam = 0.0;
    if (!(sigma_min >= sigma_0)) {
        double r = sigma_min / sigma_0;
        lam = p[CLOSED_LAMBDA_MAX] * sqrt(1.0 - r * r);
    }
    double mu = lam * lam;
    double qd0 = reach * wt / (reach * reach + mu);
    double den = det_a * det_a + mu * (a * a + b * b + c * c + d * d) + mu * mu;
    double qd1 = (det_a * (d * wr - b * wz) + mu * (a * wr + c * wz)) / den;
    double qd2 = (det_a * (a * wz - c * wr) + mu * (b * wr + d * wz)) / den;

    double h = p[CLOSED_STEP];
    const double *lo = p + CLOSED_LOWER, *hi = p + CLOSED_UPPER;
    double n0 = q[0] + h * qd0, n1 = q[1] + h * qd1, n2 = q[2] + h * qd2;
    int inside = (lo[0] <= n0 && n0 <= hi[0]) && (lo[1] <= n1 && n1 <= hi[1]) && (lo[2] <= n2 && n2 <= hi[2]);
    int n_blocked = 0;
    if (!inside) {
        double qd[3] = {qd0, qd1, qd2};
        const double w[3] = {wt, wr, wz};
        const double columns[3][3] = {{reach, 0.0, 0.0}, {0.0, a, c}, {0.0, b, d}};
        n_blocked = stop_on_limits(q, qd, w, columns, mu, h, lo, hi);
        qd0 = qd[0];
        qd1 = qd[1];
        qd2 = qd[2];
    }

    const double *l = p + CLOSED_SPEED_LIMIT;
    double peak = py_max(py_max(fabs(qd0) / l[0], fabs(qd1) / l[1]), fabs(qd2) / l[2]);
    double s_speed = peak <= 1.0 ? 1.0 : 1.0 / peak;
    if (s_speed != 1.0) {
        qd0 = qd0 * s_speed;
        qd1 = qd1 * s_speed;
        qd2 = qd2 * s_speed;
    }

    int exact = mu == 0.0 && inside && s_speed == 1.0;
    double deficit = 0.0;
    if (!exact) {
        /* math.hypot of three values; a scaled sum of squares would do, this keeps to an ulp */
        double e0 = reach * qd0 - wt, e1 = a * qd1 + b * qd2 - wr, e2 = c * qd1 + d * qd2 - wz;
        deficit = hypot(hypot(e0, e1), e2);
    }
    qdot[0] = qd0;
    qdot[1] = qd1;
    qdot[2] = qd2;
    diag[0] = sigma_min;
    diag[1] = lam;
    diag[2] = s_speed;
    diag[3] = (double)n_blocked;
    diag[4] = deficit;
}

int cosim_open_command(const double q[3], const double xdot_d[3], const double *p, double *det_sign,
                       double qdot[3], double diag[COSIM_N_DIAG])
{
    double L1 = p[OPEN_L1], L2 = p[OPEN_L2], L3 = p[OPEN_L3];
    double c1, s1, reach, a, b, c, d;
    jacobian_factors(q, L1, L2, L3, &c1, &s1, &reach, &a, &b, &c, &d);
    double vx = xdot_d[0], vy = xdot_d[1], vz = xdot_d[2];
    /* J_v qdot = v  <=>  B qdot = R^T v, B = diag(reach, A) */
    double wt = c1 * vy - s1 * vx, wr = c1 * vx + s1 * vy, wz = vz;
    double det_a = a * d - b * c;
    /* det R = -1 (columns e_t, e_r, e_z): det J_v = -reach det A = L2 L3 sin(theta_3) reach */
    double det = -reach * det_a / (L2 * L3 * (L1 + L2 + L3));
    if (reach == 0.0 || det_a == 0.0) {
        qdot[0] = qdot[1] = qdot[2] = NAN;
    } else {
        qdot[0] = wt / reach;
        qdot[1] = (d * wr - b * wz) / det_a;
        qdot[2] = (a * wz - c * wr) / det_a;
    }
    diag[0] = det;
    diag[1] = 0.0;
    diag[2] = 1.0;
    diag[3] = 0.0;
    diag[4] = 0.0;
    double sign = det > 0.0 ? 1.0 : (det < 0.0 ? -1.0 : det);  /* NaN stays NaN */
    int crossed = *det_sign != 0.0 && sign != *det_sign;
    if (fabs(det) < p[OPEN_SINGULAR_TOL] || crossed || !isfinite(det))
        return 1;
    *det_sign = sign;
    return 0;
}


/* The laws, each in the one signature the loops call them by (cosim_layout.h: cosim_laws, by kind). */

int cosim_law_closed(const double q[3], const double x[3], const double x_d[3], const double xdot_d[3],
                     const double *params, double *state, double qdot[3], double diag[COSIM_N_DIAG])
{
    (void)state;
    cosim_closed_command(q, x, x_d, xdot_d, params, qdot, diag);
    return 0;
}

int cosim_law_open(const double q[3], const double x[3], const double x_d[3], const double xdot_d[3],
                   const double *params, double *state, double qdot[3], double diag[COSIM_N_DIAG])
{
    (void)x;
    (void)x_d;
    return cosim_open_command(q, xdot_d, params, state, qdot, diag);
}
