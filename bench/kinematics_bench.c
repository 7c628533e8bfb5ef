#define _POSIX_C_SOURCE 199309L
/* Times a frame's kinematics from a cstab header (cstab_<name>_pose_jacobian: the pose and the
   Jacobian in one call, and cstab_<name>_jacobian_dot_qd, of frame 0) and Pinocchio's CppADCodeGen source of the same
   quantities (bench/codegen_sources.cpp --frame, linked in as it is) on the same states, in one
   program built with one set of flags. The peer twice: `peer` from Pinocchio's configuration (a
   continuous joint's cos and sin handed to it), `angles` from the joint angles the header takes
   (its cos and sin traced into the source: the same inputs, the same work).
   Usage: kinematics_bench header|peer|angles|diff|values PART STATES PEER_STATES REPEATS
   PART is pose_jacobian (peer: forwardKinematics + computeJointJacobians + updateFramePlacement +
   getFrameJacobian(LOCAL_WORLD_ALIGNED)) or jacobian_dot_qd (forwardKinematics(q, v, 0) +
   getFrameClassicalAcceleration(LOCAL_WORLD_ALIGNED)). Both lay their outputs out as the peer
   does: pose_jacobian oR_f (9, row-major), op_f (3) [m], J (6 x DOF, row-major); jacobian_dot_qd
   the 6 of J̇ q̇ [m/s², rad/s²]. diff prints, per output, the largest |header - peer| over the
   states; values prints, one state a line, the header's outputs, then the peer's, then the angles peer's.
   STATES holds 3n numbers per line (q, qd, qdd; qdd unread); PEER_STATES the same states as
   Pinocchio takes them (nq + 2n numbers: a continuous joint's q as cos, sin).
   Built by bench/run.py with -DCSTAB_HEADER="x.h" -DPREFIX=cstab_x -DDOF=n -DNQ=nq. */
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
#define POSE_JACOBIAN_SIZE (12 + 6 * DOF)

void pose_jacobian_forward_zero(double const *const *in, double *const *out, struct LangCAtomicFun atomicFun);
void jacobian_dot_qd_forward_zero(double const *const *in, double *const *out, struct LangCAtomicFun atomicFun);
void pose_jacobian_angles_forward_zero(double const *const *in, double *const *out, struct LangCAtomicFun atomicFun);
void jacobian_dot_qd_angles_forward_zero(double const *const *in, double *const *out, struct LangCAtomicFun atomicFun);

enum { POSE_JACOBIAN, JACOBIAN_DOT_QD };
static const char *const NAMES[] = {"pose_jacobian", "jacobian_dot_qd"};
static const generated_fn PEERS[] = {pose_jacobian_forward_zero, jacobian_dot_qd_forward_zero};
static const generated_fn ANGLE_PEERS[] = {pose_jacobian_angles_forward_zero, jacobian_dot_qd_angles_forward_zero};
static const int SIZES[] = {POSE_JACOBIAN_SIZE, 6};

static REAL states[MAX_STATES][2][DOF];
static double peer_states[MAX_STATES][NQ + 2 * DOF];
static double angle_states[MAX_STATES][2 * DOF]; /* q [rad or m], then qd */

/* The peer's outputs at peer state i (its q, then v) into out. */
static void call_peer(int part, int i, double *out)
{
    call_generated(PEERS[part], peer_states[i], out);
}

/* The peer traced from the joint angles at state i (its q, then qd), into out. */
static void call_angle_peer(int part, int i, double *out)
{
    call_generated(ANGLE_PEERS[part], angle_states[i], out);
}

/* The header's pose and Jacobian (T: 16, then J: 6 x DOF), or J̇ q̇ (6), at state i. */
static void call_header(int part, int i, REAL *out)
{
    if (part == POSE_JACOBIAN) {
        CAT(PREFIX, _pose_jacobian)(0, states[i][0], out, out + 16);
    } else {
        CAT(PREFIX, _jacobian_dot_qd)(0, states[i][0], states[i][1], out);
    }
}

/* The header's outputs in the peer's layout: T's rotation and translation, then J. */
static double header_output(int part, const REAL *mine, int k)
{
    if (part != POSE_JACOBIAN || k >= 12)
        return (double)mine[part == POSE_JACOBIAN ? k + 4 : k];
    return k < 9 ? (double)mine[4 * (k / 3) + k % 3] : (double)mine[4 * (k - 9) + 3];
}

static double mine_first(int part, int i)
{
    static REAL out[16 + 6 * DOF];
    call_header(part, i, out);
    return (double)out[0];
}

static double peer_first(int part, int i)
{
    static double out[POSE_JACOBIAN_SIZE];
    call_peer(part, i, out);
    return out[0];
}

static double angle_peer_first(int part, int i)
{
    static double out[POSE_JACOBIAN_SIZE];
    call_angle_peer(part, i, out);
    return out[0];
}

/* Calls call(part, i) for every state, `repeats` times; prints ns per call of the fastest pass over
   the states (of this thread's CPU time: on a shared machine, the time it is not running is not
   counted, and a pass another program slowed is not the fastest) and the sum of what the calls
   returned (their first outputs: nothing is optimised away). */
static void time_calls(double (*call)(int, int), int part, int count, int repeats)
{
    struct timespec t0, t1;
    double sink = 0, ns, best = -1;
    int r, i;
    for (r = 0; r < repeats; ++r) {
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t0);
        for (i = 0; i < count; ++i)
            sink += call(part, i);
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t1);
        ns = (double)(t1.tv_sec - t0.tv_sec) * 1e9 + (double)(t1.tv_nsec - t0.tv_nsec);
        if (best < 0 || ns < best)
            best = ns;
    }
    printf("%.3f %.17g\n", best / (double)count, sink);
}

int main(int argc, char **argv)
{
    static double raw[MAX_STATES * 3 * DOF];
    int count, i, j, repeats, part;
    REAL mine[16 + 6 * DOF];
    double peer[POSE_JACOBIAN_SIZE], angled[POSE_JACOBIAN_SIZE];
    if (harness_arguments(argc, argv, "kinematics_bench header|peer|angles|diff|values PART STATES PEER_STATES REPEATS", NAMES, 2,
                          &part) != 0)
        return 2;
    count = read_states(argv[3], raw, 3 * DOF, argv[4], &peer_states[0][0], NQ + 2 * DOF, MAX_STATES);
    if (count < 0)
        return 1;
    for (i = 0; i < count; ++i)
        for (j = 0; j < 2 * DOF; ++j) {
            states[i][j / DOF][j % DOF] = (REAL)raw[i * 3 * DOF + j];
            angle_states[i][j] = raw[i * 3 * DOF + j];
        }
    repeats = atoi(argv[5]);
    if (strcmp(argv[1], "diff") == 0 || strcmp(argv[1], "values") == 0) {
        static double worst[POSE_JACOBIAN_SIZE];
        const int values = strcmp(argv[1], "values") == 0;
        for (i = 0; i < count; ++i) {
            call_peer(part, i, peer);
            call_angle_peer(part, i, angled);
            call_header(part, i, mine);
            for (j = 0; j < SIZES[part]; ++j) {
                const double d = header_output(part, mine, j) - peer[j];
                if (values)
                    printf("%.17g ", header_output(part, mine, j));
                else if ((d > 0 ? d : -d) > worst[j])
                    worst[j] = d > 0 ? d : -d;
            }
            for (j = 0; values && j < SIZES[part]; ++j)
                printf("%.17g ", peer[j]);
            for (j = 0; values && j < SIZES[part]; ++j)
                printf("%.17g%c", angled[j], j + 1 < SIZES[part] ? ' ' : '\n');
        }
        for (j = 0; !values && j < SIZES[part]; ++j)
            printf("%.17g%c", worst[j], j + 1 < SIZES[part] ? ' ' : '\n');
        return 0;
    }
    time_calls(strcmp(argv[1], "peer") == 0 ? peer_first : strcmp(argv[1], "angles") == 0 ? angle_peer_first : mine_first,
               part, count, repeats);
    return 0;
}
