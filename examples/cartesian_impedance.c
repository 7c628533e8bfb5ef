/* One step of Cartesian impedance control from a cstab header alone (issue 33): the tool frame's
   pose, Jacobian and J̇ q̇ (frame 0, the header's first --frame) and the torque part give

       e    = (p_d - p, 1/2 sum_i r_i x r_d,i)            position [m] and orientation [rad] error
       F    = K e + D (xd_d - J qd)                         the impedance's wrench [N, N·m]
       qdd* = J^T (J J^T)^-1 (xdd_d - J̇ q̇)                 the task acceleration's least-norm joint one
       tau  = J^T F + torque(q, qd, qdd*) - D_n (qd - J^T (J J^T)^-1 J qd)

   (r_i, r_d,i: the columns of R and R_d; the last term is the null-space damping, zero on an arm
   of 6 joints), as `cstab simulate --controllers cartesian` runs it. The header must be named arm:
       cstab build panda --lock panda_finger_joint1=0 --lock panda_finger_joint2=0 --max-error 1% \
           --name arm -o arm.h
       cc -std=c99 -O2 -I. examples/cartesian_impedance.c -o impedance
   The step (cartesian_step) needs no library at all: no heap, no libm (J J^T is solved by LDL^T,
   no square root). main() reads, with <stdio.h> only, whitespace-separated numbers from stdin:
       q[DOF] qd[DOF] p_d[3] R_d[9] (row-major) xd_d[6] xdd_d[6] K[36] D[36] (row-major) D_n
   (rad, rad/s, m, 1, m/s and rad/s, m/s² and rad/s², N/m and N·m/rad, N·s/m and N·m·s/rad,
   N·m·s/rad) and prints tau[DOF] [N·m or N], %.17g each, on one line. */
#define CSTAB_ARM_IMPLEMENTATION /* in exactly one file, as the README shows */
#include "arm.h"

#include <stdio.h>

#define DOF CSTAB_ARM_DOF
#define TOOL 0 /* frame index: CSTAB_ARM_FRAME_<NAME> of the first --frame */

typedef cstab_arm_real real;

/* x = A^-1 b for a symmetric positive definite 6x6 A (row-major), by LDL^T: no square root. */
static void solve6(const real A[36], const real b[6], real x[6])
{
    real L[36] = {0}, d[6];
    int i, j, k;
    for (j = 0; j < 6; ++j) {
        real s = A[6 * j + j];
        for (k = 0; k < j; ++k)
            s -= L[6 * j + k] * L[6 * j + k] * d[k];
        d[j] = s;
        L[6 * j + j] = 1;
        for (i = j + 1; i < 6; ++i) {
            real t = A[6 * i + j];
            for (k = 0; k < j; ++k)
                t -= L[6 * i + k] * L[6 * j + k] * d[k];
            L[6 * i + j] = t / d[j];
        }
    }
    for (i = 0; i < 6; ++i) { /* L y = b */
        real s = b[i];
        for (k = 0; k < i; ++k)
            s -= L[6 * i + k] * x[k];
        x[i] = s;
    }
    for (i = 0; i < 6; ++i)
        x[i] /= d[i];
    for (i = 5; i >= 0; --i) { /* L^T x = y / d */
        for (k = i + 1; k < 6; ++k)
            x[i] -= L[6 * k + i] * x[k];
    }
}

/* J^T v (DOF) of a 6-vector v. */
static void transposed(const real J[6 * DOF], const real v[6], real out[DOF])
{
    int r, c;
    for (c = 0; c < DOF; ++c) {
        out[c] = 0;
        for (r = 0; r < 6; ++r)
            out[c] += J[DOF * r + c] * v[r];
    }
}

/* The torque tau [N·m or N] of one control step (the law above). */
void cartesian_step(const real q[DOF], const real qd[DOF], const real p_d[3], const real R_d[9],
                    const real xd_d[6], const real xdd_d[6], const real K[36], const real D[36], real D_n,
                    real tau[DOF])
{
    real T[16], J[6 * DOF], a[6], e[6], twist[6], F[6], JJ[36], y[6], qdd[DOF], ff[DOF], u[6], w[6], back[DOF];
    int r, c, k;
    cstab_arm_pose_jacobian(TOOL, q, T, J); /* cstab_arm_pose and cstab_arm_jacobian in one call */
    cstab_arm_jacobian_dot_qd(TOOL, q, qd, a);
    for (r = 0; r < 3; ++r) /* position error */
        e[r] = p_d[r] - T[4 * r + 3];
    for (r = 0; r < 3; ++r) /* 1/2 sum_i r_i x r_d,i: component r of column i of R is T[4 r + i] */
        e[3 + r] = 0;
    for (k = 0; k < 3; ++k) {
        const real ax = T[k], ay = T[4 + k], az = T[8 + k], bx = R_d[k], by = R_d[3 + k], bz = R_d[6 + k];
        e[3] += (real)0.5 * (ay * bz - az * by);
        e[4] += (real)0.5 * (az * bx - ax * bz);
        e[5] += (real)0.5 * (ax * by - ay * bx);
    }
    for (r = 0; r < 6; ++r) { /* J qd, then the wrench */
        twist[r] = 0;
        for (c = 0; c < DOF; ++c)
            twist[r] += J[DOF * r + c] * qd[c];
    }
    for (r = 0; r < 6; ++r) {
        F[r] = 0;
        for (c = 0; c < 6; ++c)
            F[r] += K[6 * r + c] * e[c] + D[6 * r + c] * (xd_d[c] - twist[c]);
    }
    for (r = 0; r < 6; ++r) /* J J^T */
        for (c = 0; c < 6; ++c) {
            JJ[6 * r + c] = 0;
            for (k = 0; k < DOF; ++k)
                JJ[6 * r + c] += J[DOF * r + k] * J[DOF * c + k];
        }
    for (r = 0; r < 6; ++r)
        u[r] = xdd_d[r] - a[r];
    solve6(JJ, u, y);
    transposed(J, y, qdd); /* qdd* = J^T (J J^T)^-1 (xdd_d - J̇ q̇) */
    cstab_arm_torque(q, qd, qdd, ff); /* M qdd* + c + g */
    for (r = 0; r < 6; ++r)
        u[r] = D_n * twist[r];
    solve6(JJ, u, w);
    transposed(J, w, back); /* J^T (J J^T)^-1 J (D_n qd) */
    transposed(J, F, tau);
    for (c = 0; c < DOF; ++c)
        tau[c] += ff[c] - (D_n * qd[c] - back[c]);
}

static int read_numbers(real *x, int count)
{
    int i;
    double v;
    for (i = 0; i < count; ++i) {
        if (scanf("%lf", &v) != 1)
            return 0;
        x[i] = (real)v;
    }
    return 1;
}

int main(void)
{
    real q[DOF], qd[DOF], p_d[3], R_d[9], xd_d[6], xdd_d[6], K[36], D[36], D_n, tau[DOF];
    int c;
    if (!(read_numbers(q, DOF) && read_numbers(qd, DOF) && read_numbers(p_d, 3) && read_numbers(R_d, 9)
          && read_numbers(xd_d, 6) && read_numbers(xdd_d, 6) && read_numbers(K, 36) && read_numbers(D, 36)
          && read_numbers(&D_n, 1))) {
        fprintf(stderr, "expected q[%d] qd[%d] p_d[3] R_d[9] xd_d[6] xdd_d[6] K[36] D[36] D_n on stdin\n", DOF, DOF);
        return 1;
    }
    cartesian_step(q, qd, p_d, R_d, xd_d, xdd_d, K, D, D_n, tau);
    for (c = 0; c < DOF; ++c)
        printf("%.17g%s", (double)tau[c], c + 1 < DOF ? " " : "\n");
    return 0;
}
