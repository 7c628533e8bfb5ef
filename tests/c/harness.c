/* Test harness: reads states (3n numbers each: q, qd, qdd) from stdin and prints, per state,
   one line of the parts the build names (-DHAS_TORQUE, -DHAS_GRAVITY, ...; in this order:
   torque n, gravity n, mass matrix n*n, Coriolis vector n, Coriolis matrix n*n, a fitted robot's
   friction n values), then
   in_range and state_in_range. Built with -DCSTAB_HEADER="x.h" -DPREFIX=... -DDOF=n. With -DLOADED each state has 10
   more numbers, a payload (mass, com, inertia), and the parts are their _loaded functions, with
   payload_in_range printed last. */
#include CSTAB_HEADER
#include <stdio.h>

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define REAL CAT(PREFIX, _real)
#ifdef LOADED
#define LOAD 10
#define PART(name) CAT(CAT(PREFIX, name), _loaded)
#define WITH_LOAD(...) (__VA_ARGS__, &load, out)
#else
#define LOAD 0
#define PART(name) CAT(PREFIX, name)
#define WITH_LOAD(...) (__VA_ARGS__, out)
#endif

static void print(const REAL *x, int count)
{
    int i;
    for (i = 0; i < count; ++i)
        printf("%.17g,", (double)x[i]);
}

int main(void)
{
    REAL q[DOF], qd[DOF], qdd[DOF], out[DOF * DOF];
    double x[3 * DOF + LOAD + 1];
    int i;
#ifdef LOADED
    CAT(PREFIX, _payload) load;
#endif
    for (;;) {
        for (i = 0; i < 3 * DOF + LOAD; ++i)
            if (scanf("%lf", &x[i]) != 1)
                return 0;
        for (i = 0; i < DOF; ++i) {
            q[i] = (REAL)x[i];
            qd[i] = (REAL)x[DOF + i];
            qdd[i] = (REAL)x[2 * DOF + i];
        }
        (void)qd, (void)qdd, (void)out;
#ifdef LOADED
        load.mass = (REAL)x[3 * DOF];
        for (i = 0; i < 3; ++i)
            load.com[i] = (REAL)x[3 * DOF + 1 + i];
        for (i = 0; i < 6; ++i)
            load.inertia[i] = (REAL)x[3 * DOF + 4 + i];
#endif
#ifdef HAS_TORQUE
        PART(_torque) WITH_LOAD(q, qd, qdd);
        print(out, DOF);
#endif
#ifdef HAS_GRAVITY
        PART(_gravity) WITH_LOAD(q);
        print(out, DOF);
#endif
#ifdef HAS_MASS_MATRIX
        PART(_mass_matrix) WITH_LOAD(q);
        print(out, DOF * DOF);
#endif
#ifdef HAS_CORIOLIS
        PART(_coriolis) WITH_LOAD(q, qd);
        print(out, DOF);
#endif
#ifdef HAS_CORIOLIS_MATRIX
        PART(_coriolis_matrix) WITH_LOAD(q, qd);
        print(out, DOF * DOF);
#endif
#ifdef HAS_FRICTION
        CAT(PREFIX, _friction)(qd, out);
        print(out, DOF);
#endif
        printf("%d,", CAT(PREFIX, _in_range)(q));
#ifdef LOADED
        printf("%d,", CAT(PREFIX, _state_in_range)(q, qd, qdd));
        printf("%d\n", CAT(PREFIX, _payload_in_range)(&load));
#else
        printf("%d\n", CAT(PREFIX, _state_in_range)(q, qd, qdd));
#endif
    }
}
