/*
 * robot_loop.h: the dynamic robot walk's stepping loop in C (robot_loop.c; cosim/engine/robot_loop.py
 * fills the struct and mirrors it with a ctypes.Structure: change both together).
 *
 * The reference is the Python loop of cosim/hexapod/dynamic_walk.py walk_dynamic (engine="python"):
 * the same sequence and the same arithmetic, operation for operation. Units are SI: m, rad, s.
 */
#ifndef COSIM_ROBOT_LOOP_H
#define COSIM_ROBOT_LOOP_H

#include "cosim_native.h"

#define COSIM_ROBOT_LEGS 6

/* One dynamic robot FMU instance with its six closed leg laws, its posture loop and its arrays.
 * Steps j = 0 .. n_settle - 1 stand on the plan's point 0 (nothing stored); steps j = n_settle + k are
 * the plan's points k = 0 .. n_points - 1. Arrays are C-contiguous; "6 x n x 3" is leg-major. */
typedef struct {
    fmi3Instance instance;
    fmi3GetFloat64TYPE *get;
    fmi3SetFloat64TYPE *set;
    fmi3DoStepTYPE *do_step;
    const fmi3ValueReference *out_refs;  /* n_out outputs, read into a row of Y */
    const fmi3ValueReference *cmd_refs;  /* 18 joint speed commands, leg-major */
    int64_t n_out;
    const int64_t *iq;                   /* 18: the columns of Y holding leg i's q_1..q_3, leg-major */
    const int64_t *iz;                   /* 3: the columns of Y holding the body's z, roll, pitch */
    const double *params;                /* 6 x CLOSED_N_PARAMS: each leg's closed law (its lengths the leg's) */
    const double *posture;               /* POSTURE_N_PARAMS */
    int64_t n_settle;
    int64_t n_points;
    double h;                            /* communication step, s */
    const double *body_plan;             /* n_points x body_stride: planned z, roll, pitch first in a row */
    int64_t body_stride;
    const double *feet_body;             /* 6 x n_points x 3: the planned feet, body frame */
    const double *foot_plan;             /* 6 x n_points x 3: the planned feet, leg frames */
    const double *foot_velocity;         /* 6 x n_points x 3: their velocities, m/s */
    double *Y;                           /* n_points x n_out, written: outputs read at point k */
    double *U;                           /* 6 x n_points x 3, written: commands computed at k, rad/s */
    double *targets;                     /* 6 x n_points x 3, written: foot targets at k (shifted) */
    double *corrections;                 /* n_points x 3, written: the posture corrections at k */
    double *D;                           /* n_points x 6 x COSIM_N_DIAG, written: the laws' diagnostics */
    double *scratch;                     /* n_out doubles: the outputs read while settling */
    /* State carried from one call to the next. */
    double t;                            /* the FMU's time, s, summed step by step as the Python loop does */
    double integral[3];                  /* the posture loop's integrals */
    double correction[3];                /* its corrections (height m, roll rad, pitch rad) */
} cosim_robot;

/* Run steps j = j_begin .. j_end - 1 of the walk (j_end at most n_settle + n_points): per step read the
 * outputs (checked finite after the first step), update the posture loop, compute the six legs' commands,
 * and, but for the last point, write them and step the FMU from r->t by r->h. status->k is the step j
 * concerned, status->instance 0. Returns status->code (COSIM_OK, COSIM_FMI_ERROR, COSIM_TERMINATE,
 * COSIM_NON_FINITE, COSIM_BAD_PLAN). */
int64_t cosim_robot_run(cosim_robot *r, int64_t j_begin, int64_t j_end, cosim_status *status);

#endif
