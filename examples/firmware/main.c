/* A bare-metal check of a cstab header on a Cortex-M4F: torques at fixed states, printed
   exactly (IEEE-754 bits, in hex) over semihosting, and instructions per call counted by
   SysTick under QEMU's -icount. Generate the header and the states first, e.g.
       cstab build ur5 --max-error 1% --name arm -o arm.h
   Any robot works the same way: the header is named arm by --name arm. */
#define CSTAB_ARM_IMPLEMENTATION /* in exactly one file, as the README shows */
#include "arm.h"

#include "semihost.h"
#include "states.h" /* N_STATES states: states[k][0] = q, [1] = qd, [2] = qdd */

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define REPEATS 20

typedef void (*torque_fn)(const cstab_arm_real[], const cstab_arm_real[], const cstab_arm_real[], cstab_arm_real[]);

static void empty(const cstab_arm_real q[], const cstab_arm_real qd[], const cstab_arm_real qdd[],
                  cstab_arm_real tau[])
{
    (void)q, (void)qd, (void)qdd, (void)tau;
}

/* SysTick ticks (counting down at the processor clock) spent calling f on every state REPEATS times. */
static uint32_t time_calls(volatile torque_fn f)
{
    cstab_arm_real tau[CSTAB_ARM_DOF];
    uint32_t start, stop;
    int r, k;
    SYST_CVR = 0;
    start = SYST_CVR;
    for (r = 0; r < REPEATS; ++r)
        for (k = 0; k < N_STATES; ++k)
            f(states[k][0], states[k][1], states[k][2], tau);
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

int main(void)
{
    union { cstab_arm_real real; uint32_t bits[2]; } word;
    uint32_t bits[2 * CSTAB_ARM_DOF], timing[4];
    cstab_arm_real tau[CSTAB_ARM_DOF];
    int k, j, w = (int)(sizeof(cstab_arm_real) / 4);
    for (k = 0; k < N_STATES; ++k) {
        cstab_arm_torque(states[k][0], states[k][1], states[k][2], tau);
        for (j = 0; j < CSTAB_ARM_DOF; ++j) {
            word.real = tau[j];
            bits[w * j] = word.bits[0];
            if (w == 2)
                bits[2 * j + 1] = word.bits[1];
        }
        print_line("tau", bits, w * CSTAB_ARM_DOF);
    }
    SYST_RVR = 0xFFFFFFu;
    SYST_CSR = 5u; /* processor clock, enabled, no interrupt */
    timing[0] = time_calls(cstab_arm_torque);
    timing[1] = time_calls(empty);
    timing[2] = time_loop(100000u);
    timing[3] = (uint32_t)REPEATS * N_STATES;
    print_line("ticks", timing, 4); /* torque calls, empty calls, 200000 instructions, calls */
    return 0;
}
