/*
 * kinematics.c: the per-sample kinematics around a run, in C (cosim/engine/compiled.py wraps them).
 *
 * Ports of cosim/leg/kinematics.py (_branches, _joint_frames with
 * link_mass_moment) and cosim/leg/trajectory.py (nearest_branch_path, the
 * per-sample reference), operation for operation in the same order, so the
 * values are the numpy versions' to rounding (built with -ffp-contract=off:
 * no fused multiply-adds). Every sample is independent except along the
 * branch path, which numpy can only do in guessed blocks: here it is the
 * reference's own loop. Units: m, rad, kg.
 */
#include <math.h>

#include "cosim_native.h"

/* np.pi (M_PI is not C99). */
static const double PI = 3.141592653589793;

/* numpy's float remainder (the sign of the divisor), as np.remainder / Python's %. */
static double py_mod(double a, double b)
{
    double m = fmod(a, b);
    if (m != 0.0) {
        if ((b < 0) != (m < 0))
            m += b;
    } else {
        m = copysign(0.0, b);
    }
    return m;
}

/* kinematics._wrap: into (-pi, pi]. */
static double wrap(double a) { return -(py_mod(PI - a, 2.0 * PI) - PI); }

void cosim_ik_branches(const double *P, int64_t n, int64_t p_stride, const double lengths[3], int64_t branch,
                       double *out)
{
    const double L1 = lengths[0], L2 = lengths[1], L3 = lengths[2];
    const double tol = 1e-12 * (L1 + L2 + L3) / (L2 < L3 ? L2 : L3);
    const int64_t first = branch < 0 ? 0 : branch, last = branch < 0 ? 3 : branch;
    const int64_t width = 3 * (last - first + 1);
    for (int64_t k = 0; k < n; k++) {
        const double *p = P + k * p_stride;
        double *o = out + k * width;
        double r = hypot(p[0], p[1]);
        double h = -p[2];
        double hip = r > 0 ? atan2(p[1], p[0]) : 0.0;
        for (int64_t c = first; c <= last; c++) {
            int b = (int)(c / 2), e = (int)(c % 2);
            double theta1 = b == 0 ? hip : wrap(hip + PI);
            double rho = b == 0 ? r - L1 : -r - L1;
            double c3 = (rho * rho + h * h - L2 * L2 - L3 * L3) / (2.0 * L2 * L3);
            double *q = o + 3 * (c - first);
            if (!(fabs(c3) <= 1.0 + tol)) {
                q[0] = q[1] = q[2] = NAN;
                continue;
            }
            double a3 = acos(c3 < -1.0 ? -1.0 : (c3 > 1.0 ? 1.0 : c3));
            double toward = atan2(h, rho);
            double theta3 = e == 0 ? a3 : -a3;
            double theta2 = toward - atan2(L3 * sin(theta3), L2 + L3 * cos(theta3));
            q[0] = theta1;
            q[1] = wrap(theta2);
            q[2] = wrap(theta3);
        }
    }
}

void cosim_branch_path(const double *Q, int64_t n, const double q0[3], double *path, double *reached)
{
    const double two_pi = 2.0 * PI;
    double q[3] = {q0[0], q0[1], q0[2]};
    for (int64_t k = 0; k < n; k++) {
        const double *sols = Q + 12 * k;
        double best[3] = {0.0, 0.0, 0.0}, best_cost = 0.0;
        int found = 0;
        for (int s = 0; s < 4; s++) {
            const double *x = sols + 3 * s;
            if (!isfinite(x[0]))
                continue;
            /* Whole turns chosen to sit nearest the previous configuration; the largest joint difference. */
            double u[3], cost = 0.0;
            for (int j = 0; j < 3; j++) {
                u[j] = x[j] + two_pi * nearbyint((q[j] - x[j]) / two_pi);
                double d = fabs(u[j] - q[j]);
                cost = j == 0 || d > cost || isnan(d) ? d : cost;
            }
            if (!found || cost < best_cost) {
                best_cost = cost;
                best[0] = u[0], best[1] = u[1], best[2] = u[2];
                found = 1;
            }
        }
        if (found)
            q[0] = best[0], q[1] = best[1], q[2] = best[2];
        path[3 * k] = q[0], path[3 * k + 1] = q[1], path[3 * k + 2] = q[2];
        reached[k] = found;
    }
}

void cosim_leg_mass_moment(const double *Q, int64_t n, int64_t q_stride, const double dh[12], const double rc[9],
                           const double masses[3], const double mount[12], double *acc)
{
    double cos_alpha[3], sin_alpha[3];
    for (int i = 0; i < 3; i++)
        cos_alpha[i] = cos(dh[4 * i + 1]), sin_alpha[i] = sin(dh[4 * i + 1]);
    for (int64_t k = 0; k < n; k++) {
        const double *q = Q + k * q_stride;
        /* The joint frames: axes x, y, z and origin t in the leg's base frame (kinematics._joint_frames). */
        double x[3] = {1.0, 0.0, 0.0}, y[3] = {0.0, 1.0, 0.0}, z[3] = {0.0, 0.0, 1.0}, t[3] = {0.0, 0.0, 0.0};
        double total[3] = {0.0, 0.0, 0.0};
        for (int i = 0; i < 3; i++) {
            const double a = dh[4 * i], d = dh[4 * i + 2], offset = dh[4 * i + 3], ca = cos_alpha[i], sa = sin_alpha[i];
            double th = q[i] + offset;
            double ct = cos(th), st = sin(th);
            for (int c = 0; c < 3; c++) {
                double xc = x[c] * ct + y[c] * st, yc = y[c] * ct - x[c] * st;
                x[c] = xc, y[c] = yc;
            }
            for (int c = 0; c < 3; c++)
                total[c] = total[c] + masses[i] * (x[c] * rc[3 * i] + y[c] * rc[3 * i + 1] + z[c] * rc[3 * i + 2]
                                                   + t[c]);
            if (i == 2)
                break; /* the frame after the last link is not needed */
            for (int c = 0; c < 3; c++) {
                t[c] = t[c] + x[c] * a + z[c] * d;
                double yc = y[c] * ca + z[c] * sa, zc = z[c] * ca - y[c] * sa;
                y[c] = yc, z[c] = zc;
            }
        }
        /* Into the body frame by the mount (rotation M[:, 0:3], origin M[:, 3]), added to the body's sum. */
        double m_leg = masses[0] + masses[1] + masses[2];
        for (int c = 0; c < 3; c++) {
            const double *M = mount + 4 * c;
            acc[3 * k + c] = acc[3 * k + c] + (total[0] * M[0] + total[1] * M[1] + total[2] * M[2] + m_leg * M[3]);
        }
    }
}
