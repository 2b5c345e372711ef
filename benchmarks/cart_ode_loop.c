/* Timing harness: catapult_cart_ode of the generated C library (generated/c) called in a tight C loop.
 *
 * Build (benchmarks/bench_cart_ode.py does this against a temporary copy of generated/c):
 *   gcc -std=c99 -O2 -Wall -Wextra -Wmissing-prototypes -Werror -pedantic -I <copy of generated/c> \
 *       benchmarks/cart_ode_loop.c <copy>/catapult_model.c -lm -o cart_ode_loop
 * Run:
 *   ./cart_ode_loop [evaluations=1000000]
 *
 * The state and the inputs change on every call (height, pitch, speed, thrust), and every result feeds a
 * checksum that is printed, so the compiler can neither hoist the call out of the loop nor drop it; the
 * model is in its own translation unit (no inlining across the call). All storage is static, sized by the
 * catapult_cart_ode_SZ_* macros. Output: one line "evaluations=N ns_per_eval=T checksum=C".
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "catapult_model.h"
#include "catapult_params.h"

#define NX CATAPULT_NX
#define NU CATAPULT_NU

static const casadi_real p[CATAPULT_NP] = CATAPULT_P_DEFAULT;
static const casadi_real* arg[catapult_cart_ode_SZ_ARG + 1];
static casadi_real* res[catapult_cart_ode_SZ_RES + 1];
static casadi_int iw[catapult_cart_ode_SZ_IW + 1];
static casadi_real w[catapult_cart_ode_SZ_W + 1];
static casadi_real x[NX], u[NU], xdot[NX];

static double seconds(const struct timespec* t) { return (double)t->tv_sec + 1e-9 * (double)t->tv_nsec; }

/* Vary the state and the thrust with the iteration count i (a levitating cart, gaps of about 10 mm). */
static void set_point(long i) {
  x[CATAPULT_X_Z_F] = -0.040 + 1e-7 * (double)(i % 997);  /* z_f [m] */
  x[CATAPULT_X_PHI] = 1e-5 * (double)(i % 13);            /* phi [rad] */
  x[CATAPULT_X_THETA] = 1e-4 * (double)(i % 101);         /* theta [rad] */
  x[CATAPULT_X_U] = 1e-5 * (double)(i % 2000003);         /* U [m/s], 0-20 */
  x[CATAPULT_X_Q] = 1e-3 * (double)(i % 31);              /* Q [rad/s] */
  u[CATAPULT_U_F_MOTOR] = 100.0 + (double)(i % 37);       /* motor thrust [N] */
  u[CATAPULT_U_T_UAV] = 0.1 * (double)(i % 61);           /* UAV thrust [N] */
}

int main(int argc, char* argv[]) {
  long n = 1000000, i;
  int mem, k;
  double checksum = 0.0, elapsed;
  struct timespec t0, t1;
  char* end;

  if (argc > 1) {
    n = strtol(argv[1], &end, 10);
    if (*end != '\0' || n < 1) {
      fprintf(stderr, "usage: %s [evaluations >= 1]\n", argv[0]);
      return 2;
    }
  }
  arg[CATAPULT_CART_ODE_X_INDEX] = x;
  arg[CATAPULT_CART_ODE_U_INDEX] = u;
  arg[CATAPULT_CART_ODE_P_INDEX] = p;
  res[CATAPULT_CART_ODE_XDOT_INDEX] = xdot;
  for (k = 1; k < catapult_cart_ode_SZ_RES; ++k) res[k] = 0;
  catapult_cart_ode_incref();
  mem = catapult_cart_ode_checkout();
  if (mem < 0) return 1;

  for (i = 0; i < 10000; ++i) { /* warm-up: caches, branch predictors, CPU frequency */
    set_point(i);
    if (catapult_cart_ode(arg, res, iw, w, mem)) return 1;
    checksum += xdot[i % NX];
  }
  clock_gettime(CLOCK_MONOTONIC, &t0);
  for (i = 0; i < n; ++i) {
    set_point(i);
    if (catapult_cart_ode(arg, res, iw, w, mem)) return 1;
    checksum += xdot[i % NX];
  }
  clock_gettime(CLOCK_MONOTONIC, &t1);
  elapsed = seconds(&t1) - seconds(&t0);

  catapult_cart_ode_release(mem);
  catapult_cart_ode_decref();
  printf("evaluations=%ld ns_per_eval=%.2f checksum=%.17g\n", n, 1e9 * elapsed / (double)n, checksum);
  return 0;
}
