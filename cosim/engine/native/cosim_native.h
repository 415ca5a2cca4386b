/*
 * cosim_native.h: the controllers' command functions and the compiled
 * co-simulation loop (cosim/engine/compiled.py builds, caches and loads them).
 *
 * The Python controllers in cosim/control/ are the tested reference;
 * these functions repeat their arithmetic operation for operation, so the
 * two agree to rounding (tests/test_compiled.py). Units are SI throughout:
 * angles rad, lengths m, speeds rad/s and m/s, times s.
 *
 * The structs, codes and laws' layouts are generated (cosim_layout.h, from cosim/tables.py); ctypes
 * mirrors the structs from the same table and compiled.py checks them against cosim_struct_layout() at load.
 */
#ifndef COSIM_NATIVE_H
#define COSIM_NATIVE_H

#include <stddef.h>
#include <stdint.h>

#define COSIM_ABI_VERSION 2

/* The laws (kinds, parameter vectors, the function signature), the codes and the structs, generated from
 * cosim/tables.py. */
#include "cosim_layout.h"

int cosim_abi_version(void);

/* The closed controller's command: qdot (3) and diag (COSIM_N_DIAG) =
 * (sigma_min, damping lambda, speed_scale, limit_blocked, velocity_deficit). */
void cosim_closed_command(const double q[3], const double x[3], const double x_d[3], const double xdot_d[3],
                          const double *params, double qdot[3], double diag[COSIM_N_DIAG]);

/* The open controller's command qdot = J_v^-1 xdot_d; diag = (normalised det J_v, 0, 1, 0, 0).
 * *det_sign holds the sign of the previous call's det (0 before the first); returns 1 at or
 * across a singular configuration (then *det_sign is unchanged), 0 otherwise. */
int cosim_open_command(const double q[3], const double xdot_d[3], const double *params, double *det_sign,
                       double qdot[3], double diag[COSIM_N_DIAG]);

/* Run communication points k = k_begin .. k_end - 1 of an n-step run with step h (t_k = k h):
 * read every instance's outputs into Y[k], compute its command into U[k] and D[k]; for k < n,
 * write the commands and the scheduled inputs S[k] and step every instance from t_k by h.
 * Outputs read at k >= 1 are checked to be finite. Returns status->code. */
int64_t cosim_run(int64_t k_begin, int64_t k_end, int64_t n, double h, cosim_instance *inst, int64_t n_inst,
                  cosim_status *status);

/* kinematics.c: per-sample kinematics around a run (the numpy versions in cosim/leg/ are the reference). */

/* Inverse kinematics branches (kinematics._branches) of n foot positions (rows of P, p_stride doubles apart):
 * branch 0..3 alone (out n x 3) or, for branch < 0, all four (out n x 4 x 3); NaN where a branch misses. */
void cosim_ik_branches(const double *P, int64_t n, int64_t p_stride, const double lengths[3], int64_t branch,
                       double *out);

/* The branch a velocity controller follows through the n x 4 x 3 branches Q from q0
 * (trajectory.nearest_branch_path): path n x 3; reached[k] = 1 where some branch reaches sample k, else 0. */
void cosim_branch_path(const double *Q, int64_t n, const double q0[3], double *path, double *reached);

/* sum_i m_i c_i of a leg's links at n configurations (rows of Q, q_stride doubles apart), DH rows
 * dh = (a, alpha, d, theta_offset) x 3, link centres rc (3 x 3, joint frames) and masses, carried into
 * the body by the mount (3 x 4: rotation, origin) and added to acc (n x 3, kg m) (walk.robot_com). */
void cosim_leg_mass_moment(const double *Q, int64_t n, int64_t q_stride, const double dh[12], const double rc[9],
                           const double masses[3], const double mount[12], double *acc);

#endif
