/* Test harness: reads states (3n numbers each: q, qd, qdd) from stdin and prints
   n torques and in_range per state. Built with -DCSTAB_HEADER="x.h" -DPREFIX=... */
#include CSTAB_HEADER
#include <stdio.h>

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define REAL CAT(PREFIX, _real)
#define TORQUE CAT(PREFIX, _torque)
#define IN_RANGE CAT(PREFIX, _in_range)

int main(void)
{
    REAL q[DOF], qd[DOF], qdd[DOF], tau[DOF];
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
        TORQUE(q, qd, qdd, tau);
        for (i = 0; i < DOF; ++i)
            printf("%.17g,", (double)tau[i]);
        printf("%d\n", IN_RANGE(q));
    }
}
