/* A bare-metal check of a cstab header on a Cortex-M4F: torques (and every other part the
   header holds: gravity, mass matrix, Coriolis vector and matrix, and frame 0's pose, Jacobian,
   both in one call, and J̇ q̇ when the header carries frames) at fixed states, printed
   exactly (IEEE-754 bits, in hex) over semihosting, and instructions per call of each counted
   by SysTick under QEMU's -icount. Generate the header and the states first, both at once:
       python -m cstab.analysis.firmware ur5 --max-error 1% --write fw    (fw/arm.h, fw/states.h)
       make -C examples/firmware HEADERS=$PWD/fw run
   Any robot works the same way: the header is named arm (as cstab build --name arm names it). */
#define CSTAB_ARM_IMPLEMENTATION /* in exactly one file, as the README shows */
#include "arm.h"

#include "semihost.h"
#include "states.h" /* N_STATES states: states[k][0] = q, [1] = qd, [2] = qdd */

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define REPEATS 20

#define N_MATRIX (CSTAB_ARM_DOF * CSTAB_ARM_DOF)
#define N_OUT (N_MATRIX + 6 * CSTAB_ARM_DOF + 16) /* room for any part's output */

typedef void (*torque_fn)(const cstab_arm_real[], const cstab_arm_real[], const cstab_arm_real[], cstab_arm_real[]);

/* Each part called as the torque is (q, qd, qdd, out), so one timer serves them all: the torque
   directly, the others through a wrapper that the compiler may inline them into (a few
   instructions of call overhead, beyond the empty baseline's, at most). */
#ifdef CSTAB_ARM_HAS_GRAVITY
static void gravity_part(const cstab_arm_real q[], const cstab_arm_real qd[], const cstab_arm_real qdd[],
                         cstab_arm_real out[])
{
    (void)qd, (void)qdd;
    cstab_arm_gravity(q, out);
}
#endif
#ifdef CSTAB_ARM_HAS_MASS_MATRIX
static void mass_matrix_part(const cstab_arm_real q[], const cstab_arm_real qd[], const cstab_arm_real qdd[],
                             cstab_arm_real out[])
{
    (void)qd, (void)qdd;
    cstab_arm_mass_matrix(q, out);
}
#endif
#ifdef CSTAB_ARM_HAS_CORIOLIS
static void coriolis_part(const cstab_arm_real q[], const cstab_arm_real qd[], const cstab_arm_real qdd[],
                          cstab_arm_real out[])
{
    (void)qdd;
    cstab_arm_coriolis(q, qd, out);
}
#endif
#ifdef CSTAB_ARM_HAS_CORIOLIS_MATRIX
static void coriolis_matrix_part(const cstab_arm_real q[], const cstab_arm_real qd[], const cstab_arm_real qdd[],
                                 cstab_arm_real out[])
{
    (void)qdd;
    cstab_arm_coriolis_matrix(q, qd, out);
}
#endif
#ifdef CSTAB_ARM_HAS_MASS_MATRIX_INVERSE
static void mass_matrix_inverse_part(const cstab_arm_real q[], const cstab_arm_real qd[], const cstab_arm_real qdd[],
                                     cstab_arm_real out[])
{
    (void)qd, (void)qdd;
    cstab_arm_mass_matrix_inverse(q, out);
}
#endif
#ifdef CSTAB_ARM_HAS_FORWARD_DYNAMICS
/* The state's third vector taken as the torque [N·m or N]. */
static void forward_dynamics_part(const cstab_arm_real q[], const cstab_arm_real qd[], const cstab_arm_real qdd[],
                                  cstab_arm_real out[])
{
    cstab_arm_forward_dynamics(q, qd, qdd, out);
}
#endif

/* The kinematics parts of frame 0 (the header's first --frame), called the same way. */
#ifdef CSTAB_ARM_HAS_POSE
static void pose_part(const cstab_arm_real q[], const cstab_arm_real qd[], const cstab_arm_real qdd[],
                      cstab_arm_real out[])
{
    (void)qd, (void)qdd;
    cstab_arm_pose(0, q, out);
}
#endif
#ifdef CSTAB_ARM_HAS_JACOBIAN
static void jacobian_part(const cstab_arm_real q[], const cstab_arm_real qd[], const cstab_arm_real qdd[],
                          cstab_arm_real out[])
{
    (void)qd, (void)qdd;
    cstab_arm_jacobian(0, q, out);
}
#endif
#ifdef CSTAB_ARM_HAS_POSE_JACOBIAN
static void pose_jacobian_part(const cstab_arm_real q[], const cstab_arm_real qd[], const cstab_arm_real qdd[],
                               cstab_arm_real out[])
{
    (void)qd, (void)qdd;
    cstab_arm_pose_jacobian(0, q, out, out + 16);
}
#endif
#ifdef CSTAB_ARM_HAS_JACOBIAN_DOT_QD
static void jacobian_dot_qd_part(const cstab_arm_real q[], const cstab_arm_real qd[], const cstab_arm_real qdd[],
                                 cstab_arm_real out[])
{
    (void)qdd;
    cstab_arm_jacobian_dot_qd(0, q, qd, out);
}
#endif

static void empty(const cstab_arm_real q[], const cstab_arm_real qd[], const cstab_arm_real qdd[],
                  cstab_arm_real out[])
{
    (void)q, (void)qd, (void)qdd, (void)out;
}

/* SysTick ticks (counting down at the processor clock) spent calling f on every state REPEATS times. */
static uint32_t time_calls(volatile torque_fn f)
{
    cstab_arm_real out[N_OUT];
    uint32_t start, stop;
    int r, k;
    SYST_CVR = 0;
    start = SYST_CVR;
    for (r = 0; r < REPEATS; ++r)
        for (k = 0; k < N_STATES; ++k)
            f(states[k][0], states[k][1], states[k][2], out);
    stop = SYST_CVR;
    return (start - stop) & 0xFFFFFFu;
}

/* Ticks for a loop of exactly 2 * n instructions, to turn ticks into instructions. */
static uint32_t time_loop(uint32_t n)
{
    uint32_t start, stop;
    SYST_CVR = 0;
    start = SYST_CVR;
    __asm volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
    stop = SYST_CVR;
    return (start - stop) & 0xFFFFFFu;
}

static void print_line(const char *label, const uint32_t *values, int count)
{
    int i;
    semihost_write(label);
    for (i = 0; i < count; ++i) {
        semihost_write(" ");
        semihost_hex(values[i]);
    }
    semihost_write("\n");
}

/* The part's outputs at every state, a line each ("<label> <hex words>"), then its ticks. */
static void check_part(const char *label, torque_fn f, int count)
{
    union { cstab_arm_real real; uint32_t bits[2]; } word;
    uint32_t bits[2 * N_OUT], ticks;
    cstab_arm_real out[N_OUT];
    int k, j, w = (int)(sizeof(cstab_arm_real) / 4);
    for (k = 0; k < N_STATES; ++k) {
        f(states[k][0], states[k][1], states[k][2], out);
        for (j = 0; j < count; ++j) {
            word.real = out[j];
            bits[w * j] = word.bits[0];
            if (w == 2)
                bits[2 * j + 1] = word.bits[1];
        }
        print_line(label, bits, w * count);
    }
    ticks = time_calls(f);
    semihost_write("part_ticks ");
    semihost_write(label);
    semihost_write(" ");
    semihost_hex(ticks);
    semihost_write("\n");
}

int main(void)
{
    uint32_t timing[4];
    SYST_RVR = 0xFFFFFFu;
    SYST_CSR = 5u; /* processor clock, enabled, no interrupt */
#ifdef CSTAB_ARM_HAS_TORQUE
    check_part("tau", cstab_arm_torque, CSTAB_ARM_DOF);
#endif
#ifdef CSTAB_ARM_HAS_GRAVITY
    check_part("gravity", gravity_part, CSTAB_ARM_DOF);
#endif
#ifdef CSTAB_ARM_HAS_MASS_MATRIX
    check_part("mass_matrix", mass_matrix_part, N_MATRIX);
#endif
#ifdef CSTAB_ARM_HAS_CORIOLIS
    check_part("coriolis", coriolis_part, CSTAB_ARM_DOF);
#endif
#ifdef CSTAB_ARM_HAS_CORIOLIS_MATRIX
    check_part("coriolis_matrix", coriolis_matrix_part, N_MATRIX);
#endif
#ifdef CSTAB_ARM_HAS_MASS_MATRIX_INVERSE
    check_part("mass_matrix_inverse", mass_matrix_inverse_part, N_MATRIX);
#endif
#ifdef CSTAB_ARM_HAS_FORWARD_DYNAMICS
    check_part("forward_dynamics", forward_dynamics_part, CSTAB_ARM_DOF);
#endif
#ifdef CSTAB_ARM_HAS_POSE
    check_part("pose", pose_part, 16);
#endif
#ifdef CSTAB_ARM_HAS_JACOBIAN
    check_part("jacobian", jacobian_part, 6 * CSTAB_ARM_DOF);
#endif
#ifdef CSTAB_ARM_HAS_POSE_JACOBIAN
    check_part("pose_jacobian", pose_jacobian_part, 16 + 6 * CSTAB_ARM_DOF);
#endif
#ifdef CSTAB_ARM_HAS_JACOBIAN_DOT_QD
    check_part("jacobian_dot_qd", jacobian_dot_qd_part, 6);
#endif
    timing[0] = 0;
    timing[1] = time_calls(empty);
    timing[2] = time_loop(100000u);
    timing[3] = (uint32_t)REPEATS * N_STATES;
    print_line("ticks", timing, 4); /* (unused), empty calls, 200000 instructions, calls */
    return 0;
}
