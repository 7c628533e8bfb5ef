/* ARM semihosting (bkpt 0xAB): write a string to the host, and exit. QEMU needs
   -semihosting-config enable=on,target=native. */
#include "semihost.h"

static int semihost(int op, const void *arg)
{
    register int r0 __asm("r0") = op;
    register const void *r1 __asm("r1") = arg;
    __asm volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void semihost_write(const char *text)
{
    semihost(0x04, text); /* SYS_WRITE0 */
}

void semihost_exit(int code)
{
    semihost(0x18, (const void *)(code == 0 ? 0x20026 : 0x20024)); /* SYS_EXIT: stopped, or run-time error */
    for (;;) {
    }
}

void semihost_hex(uint32_t value)
{
    char text[9];
    int i;
    for (i = 7; i >= 0; --i, value >>= 4)
        text[i] = "0123456789abcdef"[value & 15u];
    text[8] = 0;
    semihost_write(text);
}
