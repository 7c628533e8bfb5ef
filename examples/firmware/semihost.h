#ifndef SEMIHOST_H
#define SEMIHOST_H
#include <stdint.h>
void semihost_write(const char *text);
void semihost_hex(uint32_t value);
void semihost_exit(int code);
#endif
