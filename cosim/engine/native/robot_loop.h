/*
 * robot_loop.h: the dynamic robot walk's stepping loop in C (robot_loop.c; cosim/engine/robot_loop.py
 * fills the struct, generated with its ctypes mirror from cosim/tables.py).
 *
 * The reference is the Python loop of cosim/hexapod/dynamic_walk.py walk_dynamic (engine="python"):
 * the same sequence and the same arithmetic, operation for operation. Units are SI: m, rad, s.
 */
#ifndef COSIM_ROBOT_LOOP_H
#define COSIM_ROBOT_LOOP_H

#include "cosim_native.h"

/* cosim_robot (one robot FMU instance with its legs' law, posture loop and arrays) is in cosim_layout.h. */

/* Run steps j = j_begin .. j_end - 1 of the walk (j_end at most n_settle + n_points): per step read the
 * outputs (checked finite after the first step), update the posture loop, compute the six legs' commands,
 * and, but for the last point, write them and step the FMU from r->t by r->h. status->k is the step j
 * concerned, status->instance 0. Returns status->code (COSIM_OK, COSIM_FMI_ERROR, COSIM_TERMINATE,
 * COSIM_NON_FINITE, COSIM_SINGULAR, COSIM_BAD_PLAN). */
int64_t cosim_robot_run(cosim_robot *r, int64_t j_begin, int64_t j_end, cosim_status *status);

#endif
