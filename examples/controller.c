/*
 * controller.c: a 1 kHz operational-space control loop around the generated law.
 *
 * Written against generated/panda (tip panda_hand_tcp, 6-D task in the world frame);
 * for another robot, include its header and replace the prefix panda_ / PANDA_.
 * The hardware calls (read_state, send_torques) are stubs: they hold the robot still
 * at a fixed configuration so that the skeleton runs anywhere. Replace them with
 * your robot's interface and the sleep with your real-time scheduler's.
 *
 * Build:  cc -std=c99 -O2 -I generated/panda examples/controller.c generated/panda/panda.c -lm
 * Run:    ./a.out [cycles]     (default 1000: one second)
 */
#define _POSIX_C_SOURCE 200112L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "panda.h"

#define NV PANDA_NV
#define M PANDA_TASK_DIM

/* --- the robot's interface: stubs ------------------------------------------ */

static void read_state(double *q, double *qd)
{
  static const double home[NV] = {0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785};
  int i;
  for (i = 0; i < NV; ++i) {
    q[i] = home[i];
    qd[i] = 0.0;
  }
}

static void send_torques(const double *tau) { (void)tau; }

/* --- the task error ---------------------------------------------------------- */

/* The rotation vector e (root axes) with exp(e) R = R_ref, for small errors:
   e = vee(R_ref R^T - R R_ref^T) / 2 (exact to first order). Matrices column-major. */
static void orientation_error(const double *R_ref, const double *R, double *e)
{
  double A[9];
  int i, j, k;
  for (i = 0; i < 3; ++i) {
    for (j = 0; j < 3; ++j) {
      double s = 0.0;
      for (k = 0; k < 3; ++k) s += R_ref[i + 3 * k] * R[j + 3 * k] - R[i + 3 * k] * R_ref[j + 3 * k];
      A[i + 3 * j] = 0.5 * s;
    }
  }
  e[0] = A[2 + 3 * 1];
  e[1] = A[0 + 3 * 2];
  e[2] = A[1 + 3 * 0];
}

/* --- one control cycle -------------------------------------------------------- */

struct gains {
  double kp, kd;         /* task PD, per unit of Lambda [1/s^2, 1/s] */
  double posture_kp, posture_kd;
  double damping;        /* used only where Omega is singular */
};

/* tau for the state (q, qd) holding the tip at (p_ref, R_ref) and the joints near q_ref.
   Returns 0, or 1 where it had to fall back to the damped law (a singular pose). */
static int control(const struct gains *g, const double *q, const double *qd, const double *p_ref,
                   const double *R_ref, const double *q_ref, double *tau)
{
  double pos[3], rot[9], J[M * NV], grav[NV], tau0[NV], a_des[M], e[M], v[M];
  int i, j;
  panda_pose(q, pos, rot);
  panda_jacobian(q, J);
  panda_joint_gravity(q, grav);
  for (i = 0; i < 3; ++i) e[i] = p_ref[i] - pos[i];
  orientation_error(R_ref, rot, e + 3);
  for (i = 0; i < M; ++i) {
    v[i] = 0.0;
    for (j = 0; j < NV; ++j) v[i] += J[i + M * j] * qd[j];  /* the tip twist J qd */
    a_des[i] = g->kp * e[i] - g->kd * v[i];
  }
  for (j = 0; j < NV; ++j) tau0[j] = g->posture_kp * (q_ref[j] - q[j]) - g->posture_kd * qd[j] + grav[j];
  if (panda_osc(q, qd, a_des, tau0, tau) == 0) return 0;
  panda_osc_damped(q, qd, a_des, tau0, g->damping, tau);
  return 1;
}

int main(int argc, char **argv)
{
  const struct gains gains = {400.0, 40.0, 25.0, 10.0, 1e-3};
  const long period_ns = 1000000L; /* 1 kHz */
  long cycles = argc > 1 ? strtol(argv[1], NULL, 10) : 1000;
  double q[NV], qd[NV], tau[NV], q_ref[NV], p_ref[3], R_ref[9];
  struct timespec next;
  long c;
  int damped = 0, i;

  read_state(q, qd);
  for (i = 0; i < NV; ++i) q_ref[i] = q[i];
  panda_pose(q, p_ref, R_ref); /* hold the start pose */
  clock_gettime(CLOCK_MONOTONIC, &next);
  for (c = 0; c < cycles; ++c) {
    read_state(q, qd);
    damped += control(&gains, q, qd, p_ref, R_ref, q_ref, tau);
    send_torques(tau);
    next.tv_nsec += period_ns;
    if (next.tv_nsec >= 1000000000L) {
      next.tv_nsec -= 1000000000L;
      next.tv_sec += 1;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, NULL);
  }
  for (i = 0; i < NV; ++i) {
    if (!isfinite(tau[i])) return 1;
    printf("tau[%d] = %.6f\n", i, tau[i]);
  }
  printf("%ld cycles, %d damped\n", cycles, damped);
  return 0;
}
