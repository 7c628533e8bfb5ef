#define _POSIX_C_SOURCE 199309L
/* Times one quantity from a cstab header and from Pinocchio's CppADCodeGen source of the same
   quantity (bench/codegen_sources.cpp, linked in as it is) on the same states, in one program
   built with one set of flags.
   Usage: compute_bench header|peer|diff PART STATES PEER_STATES REPEATS
   PART is torque (peer: rnea), gravity (computeGeneralizedGravity), mass_matrix (crba, M's upper
   triangle) or coriolis (nonLinearEffects with gravity off); with -DFORWARD (a header that has
   them) also forward_dynamics (aba: the state's third vector is the torque) and
   mass_matrix_inverse (computeMinverse, M^-1's upper triangle). diff prints, per row, the largest
   |header - peer| over the states (a matrix: sum_j |d_ij|, the upper triangle mirrored).
   STATES holds 3n numbers per line (q, qd, qdd or tau); PEER_STATES the same states as Pinocchio
   takes them (nq + 2n numbers: a continuous joint's q as cos, sin).
   Built by bench/run.py with -DCSTAB_HEADER="x.h" -DPREFIX=cstab_x -DDOF=n -DNQ=nq [-DFORWARD]. */
#include CSTAB_HEADER
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "peer_harness.h"

#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#define REAL CAT(PREFIX, _real)
#define MAX_STATES 2048

void rnea_forward_zero(double const *const *in, double *const *out, struct LangCAtomicFun atomicFun);
void gravity_forward_zero(double const *const *in, double *const *out, struct LangCAtomicFun atomicFun);
void crba_forward_zero(double const *const *in, double *const *out, struct LangCAtomicFun atomicFun);
void coriolis_forward_zero(double const *const *in, double *const *out, struct LangCAtomicFun atomicFun);
void aba_forward_zero(double const *const *in, double *const *out, struct LangCAtomicFun atomicFun);
void minv_forward_zero(double const *const *in, double *const *out, struct LangCAtomicFun atomicFun);

enum { TORQUE, GRAVITY, MASS_MATRIX, CORIOLIS, FORWARD_DYNAMICS, MASS_MATRIX_INVERSE };
static const char *const NAMES[] = {"torque", "gravity", "mass_matrix", "coriolis", "forward_dynamics",
                                    "mass_matrix_inverse"};
#ifdef FORWARD
#define PARTS 6
static const generated_fn PEERS[] = {rnea_forward_zero, gravity_forward_zero, crba_forward_zero, coriolis_forward_zero,
                                     aba_forward_zero, minv_forward_zero};
#else
#define PARTS 4
static const generated_fn PEERS[] = {rnea_forward_zero, gravity_forward_zero, crba_forward_zero, coriolis_forward_zero};
#endif

static REAL states[MAX_STATES][3][DOF];
static double peer_states[MAX_STATES][NQ + 2 * DOF];

/* The peer's value at peer state i into out (n values, or M's upper triangle). */
static void call_peer(int part, int i, double *out)
{
    call_generated(PEERS[part], peer_states[i], out);
}

static void call_header(int part, int i, REAL *out)
{
    if (part == TORQUE)
        CAT(PREFIX, _torque)(states[i][0], states[i][1], states[i][2], out);
    else if (part == GRAVITY)
        CAT(PREFIX, _gravity)(states[i][0], out);
    else if (part == MASS_MATRIX)
        CAT(PREFIX, _mass_matrix)(states[i][0], out);
#ifdef FORWARD
    else if (part == FORWARD_DYNAMICS)
        CAT(PREFIX, _forward_dynamics)(states[i][0], states[i][1], states[i][2], out);
    else if (part == MASS_MATRIX_INVERSE)
        CAT(PREFIX, _mass_matrix_inverse)(states[i][0], out);
#endif
    else
        CAT(PREFIX, _coriolis)(states[i][0], states[i][1], out);
}

/* Row j of the part's difference: |d| for vectors, sum_k |dM_jk| for a matrix (the peer's upper triangle). */
static double row_difference(int part, int j, const REAL *mine, const double *peer)
{
    double row = 0;
    int k;
    if (part != MASS_MATRIX && part != MASS_MATRIX_INVERSE) {
        const double d = (double)mine[j] - peer[j];
        return d > 0 ? d : -d;
    }
    for (k = 0; k < DOF; ++k) {
        const int a = j < k ? j : k, b = j < k ? k : j; /* upper triangle, row by row */
        const double d = (double)mine[j * DOF + k] - peer[a * DOF - a * (a - 1) / 2 + (b - a)];
        row += d > 0 ? d : -d;
    }
    return row;
}

int main(int argc, char **argv)
{
    static double raw[MAX_STATES * 3 * DOF];
    int count, i, r, repeats, part;
    double sink = 0, ns;
    struct timespec t0, t1;
    REAL mine[DOF * DOF];
    double peer[DOF * DOF];
    if (harness_arguments(argc, argv, "compute_bench header|peer|diff PART STATES PEER_STATES REPEATS", NAMES, PARTS, &part) != 0)
        return 2;
    count = read_states(argv[3], raw, 3 * DOF, argv[4], &peer_states[0][0], NQ + 2 * DOF, MAX_STATES);
    if (count < 0)
        return 1;
    for (i = 0; i < count * 3 * DOF; ++i)
        states[i / (3 * DOF)][(i % (3 * DOF)) / DOF][i % DOF] = (REAL)raw[i];
    repeats = atoi(argv[5]);
    if (strcmp(argv[1], "diff") == 0) {
        double worst[DOF] = {0};
        int j;
        for (i = 0; i < count; ++i) {
            call_peer(part, i, peer);
            call_header(part, i, mine);
            for (j = 0; j < DOF; ++j) {
                const double row = row_difference(part, j, mine, peer);
                if (row > worst[j])
                    worst[j] = row;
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
                call_peer(part, i, peer);
                sink += peer[0];
            }
    } else {
        for (r = 0; r < repeats; ++r)
            for (i = 0; i < count; ++i) {
                call_header(part, i, mine);
                sink += (double)mine[0];
            }
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    ns = (double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec);
    printf("%.3f %.17g\n", ns / ((double)repeats * count), sink);
    return 0;
}
