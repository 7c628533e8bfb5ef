/* Test harness of the model's parts: reads states (3n numbers each: q, qd, qdd) from stdin and
   prints, per state, one line of torque (n), gravity (n), mass matrix (n*n), Coriolis vector (n)
   and Coriolis matrix (n*n) values, then in_range. Built with -DCSTAB_HEADER="x.h" -DPREFIX=...
   -DDOF=n; a part the header lacks (--parts) prints as nan. */
#include CSTAB_HEADER
#include <stdio.h>

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define REAL CAT(PREFIX, _real)

static void print(const REAL *x, int count, int have)
{
    int i;
    for (i = 0; i < count; ++i) {
        if (have)
            printf("%.17g,", (double)x[i]);
        else
            printf("nan,");
    }
}

int main(void)
{
    REAL q[DOF], qd[DOF], qdd[DOF], tau[DOF], g[DOF], M[DOF * DOF], cor[DOF], C[DOF * DOF];
    double x[3 * DOF];
    int i;
    for (;;) {
        for (i = 0; i < 3 * DOF; ++i)
            if (scanf("%lf", &x[i]) != 1)
                return 0;
        for (i = 0; i < DOF; ++i) {
            q[i] = (REAL)x[i];
            qd[i] = (REAL)x[DOF + i];
            qdd[i] = (REAL)x[2 * DOF + i];
        }
        (void)qd, (void)qdd;
#ifdef HAS_TORQUE
        CAT(PREFIX, _torque)(q, qd, qdd, tau);
#endif
#ifdef HAS_GRAVITY
        CAT(PREFIX, _gravity)(q, g);
#endif
#ifdef HAS_MASS_MATRIX
        CAT(PREFIX, _mass_matrix)(q, M);
#endif
#ifdef HAS_CORIOLIS
        CAT(PREFIX, _coriolis)(q, qd, cor);
#endif
#ifdef HAS_CORIOLIS_MATRIX
        CAT(PREFIX, _coriolis_matrix)(q, qd, C);
#endif
        print(tau, DOF, HAVE_TORQUE);
        print(g, DOF, HAVE_GRAVITY);
        print(M, DOF * DOF, HAVE_MASS_MATRIX);
        print(cor, DOF, HAVE_CORIOLIS);
        print(C, DOF * DOF, HAVE_CORIOLIS_MATRIX);
        printf("%d\n", CAT(PREFIX, _in_range)(q));
    }
}
