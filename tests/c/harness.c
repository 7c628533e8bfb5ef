/* Test harness: reads states (3n numbers each: q, qd, qdd) from stdin and prints, per state,
   one line of the parts the build names (-DHAS_TORQUE, -DHAS_GRAVITY, ...; in this order:
   torque n, gravity n, mass matrix n*n, Coriolis vector n, Coriolis matrix n*n, a fitted robot's
   friction n values), then
   in_range. Built with -DCSTAB_HEADER="x.h" -DPREFIX=... -DDOF=n. */
#include CSTAB_HEADER
#include <stdio.h>

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define REAL CAT(PREFIX, _real)

static void print(const REAL *x, int count)
{
    int i;
    for (i = 0; i < count; ++i)
        printf("%.17g,", (double)x[i]);
}

int main(void)
{
    REAL q[DOF], qd[DOF], qdd[DOF], out[DOF * DOF];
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
        (void)qd, (void)qdd, (void)out;
#ifdef HAS_TORQUE
        CAT(PREFIX, _torque)(q, qd, qdd, out);
        print(out, DOF);
#endif
#ifdef HAS_GRAVITY
        CAT(PREFIX, _gravity)(q, out);
        print(out, DOF);
#endif
#ifdef HAS_MASS_MATRIX
        CAT(PREFIX, _mass_matrix)(q, out);
        print(out, DOF * DOF);
#endif
#ifdef HAS_CORIOLIS
        CAT(PREFIX, _coriolis)(q, qd, out);
        print(out, DOF);
#endif
#ifdef HAS_CORIOLIS_MATRIX
        CAT(PREFIX, _coriolis_matrix)(q, qd, out);
        print(out, DOF * DOF);
#endif
#ifdef HAS_FRICTION
        CAT(PREFIX, _friction)(qd, out);
        print(out, DOF);
#endif
        printf("%d\n", CAT(PREFIX, _in_range)(q));
    }
}
