#define _POSIX_C_SOURCE 199309L
/* Times a cstab header and Pinocchio's CppADCodeGen RNEA (its generated C source, linked in
   as it is) on the same states, in one program built with one set of flags.
   Usage: compute_bench header|peer|diff STATES PEER_STATES REPEATS
   diff prints, per joint, the largest |header - peer| torque over the states.
   STATES holds 3n numbers per line (q, qd, qdd); PEER_STATES the same states as Pinocchio
   takes them (nq + 2n numbers: a continuous joint's q as cos, sin).
   Built by bench/run.py with -DCSTAB_HEADER="x.h" -DPREFIX=cstab_x -DDOF=n -DNQ=nq. */
#include CSTAB_HEADER
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define REAL CAT(PREFIX, _real)
#define TORQUE CAT(PREFIX, _torque)
#define MAX_STATES 2048

struct LangCAtomicFun {
    void *libModel;
    int (*forward)(void *, int, int, int, const void *, void *);
    int (*reverse)(void *, int, int, const void *, void *, const void *);
};
void rnea_forward_zero(double const *const *in, double *const *out, struct LangCAtomicFun atomicFun);

static REAL states[MAX_STATES][3][DOF];
static double peer_states[MAX_STATES][NQ + 2 * DOF];

static struct LangCAtomicFun none;

/* Pinocchio's generated RNEA at peer state i, into tau. */
static void call_peer(int i, double *tau)
{
    const double *in[1];
    double *out[1];
    in[0] = peer_states[i];
    out[0] = tau;
    rnea_forward_zero(in, out, none);
}

static int read_rows(const char *path, int width, double *dest, int stride)
{
    FILE *f = fopen(path, "r");
    int count = 0, i;
    if (!f)
        return -1;
    while (count < MAX_STATES) {
        for (i = 0; i < width; ++i)
            if (fscanf(f, "%lf", &dest[count * stride + i]) != 1)
                goto done;
        ++count;
    }
done:
    fclose(f);
    return count;
}

int main(int argc, char **argv)
{
    static double raw[MAX_STATES * 3 * DOF];
    int count, i, r, repeats;
    double sink = 0, ns;
    struct timespec t0, t1;
    REAL tau[DOF];
    double peer_tau[DOF];
    if (argc != 5) {
        fprintf(stderr, "usage: compute_bench header|peer|diff STATES PEER_STATES REPEATS\n");
        return 2;
    }
    count = read_rows(argv[2], 3 * DOF, raw, 3 * DOF);
    if (count <= 0 || read_rows(argv[3], NQ + 2 * DOF, &peer_states[0][0], NQ + 2 * DOF) != count)
        return 1;
    for (i = 0; i < count * 3 * DOF; ++i)
        states[i / (3 * DOF)][(i % (3 * DOF)) / DOF][i % DOF] = (REAL)raw[i];
    repeats = atoi(argv[4]);
    if (strcmp(argv[1], "diff") == 0) {
        double worst[DOF] = {0};
        int j;
        for (i = 0; i < count; ++i) {
            call_peer(i, peer_tau);
            TORQUE(states[i][0], states[i][1], states[i][2], tau);
            for (j = 0; j < DOF; ++j) {
                const double d = (double)tau[j] - peer_tau[j];
                if (d > worst[j] || -d > worst[j])
                    worst[j] = d > 0 ? d : -d;
            }
        }
        for (j = 0; j < DOF; ++j)
            printf("%.17g%c", worst[j], j + 1 < DOF ? ' ' : '\n');
        return 0;
    }
    clock_gettime(CLOCK_MONOTONIC, &t0);
    if (strcmp(argv[1], "peer") == 0) {
        for (r = 0; r < repeats; ++r)
            for (i = 0; i < count; ++i) {
                call_peer(i, peer_tau);
                sink += peer_tau[0];
            }
    } else {
        for (r = 0; r < repeats; ++r)
            for (i = 0; i < count; ++i) {
                TORQUE(states[i][0], states[i][1], states[i][2], tau);
                sink += (double)tau[0];
            }
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    ns = (double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec);
    printf("%.3f %.17g\n", ns / ((double)repeats * count), sink);
    return 0;
}
