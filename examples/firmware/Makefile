# Bare-metal build of a cstab header for the mps2-an386 board (Cortex-M4F), run under QEMU.
#   make HEADERS=DIR        build DIR/fw.elf from main.c with DIR/arm.h and DIR/states.h
#   make HEADERS=DIR run    run it: torques and SysTick counts on stdout (semihosting)
# Needs gcc-arm-none-eabi and qemu-system-arm (Debian packages of those names).
HEADERS ?= .
CC      := arm-none-eabi-gcc
QEMU    := qemu-system-arm
HERE    := $(dir $(lastword $(MAKEFILE_LIST)))
CFLAGS  := -std=c99 -Wall -Wextra -Werror -O2 -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
           -ffreestanding -fno-builtin -fno-tree-loop-distribute-patterns -ffunction-sections -fdata-sections
LDFLAGS := -nostdlib -T $(HERE)mps2_an386.ld -Wl,--gc-sections
SOURCES := $(HERE)main.c $(HERE)startup.c $(HERE)semihost.c

.PHONY: all run
all: $(HEADERS)/fw.elf

$(HEADERS)/fw.elf: $(SOURCES) $(HEADERS)/arm.h $(HEADERS)/states.h
	$(CC) $(CFLAGS) -I$(HERE) -I$(HEADERS) $(SOURCES) $(LDFLAGS) -lgcc -o $@

run: $(HEADERS)/fw.elf
	timeout 120 $(QEMU) -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none -serial none \
	  -semihosting-config enable=on,target=native -icount shift=0 -kernel $<
