# Bare-metal build of a cstab header for QEMU's mps2-an386 board (Cortex-M4F, the default) or
# mps2-an385 (Cortex-M3, no FPU: TARGET=cortex-m3, soft float from libgcc), run under QEMU.
#   make HEADERS=DIR [TARGET=cortex-m3]       build DIR/fw.elf from main.c with DIR/arm.h and DIR/states.h
#     (both written by: python -m cstab.analysis.firmware ROBOT --max-error 1% [--real fixed32] --write DIR)
#   make HEADERS=DIR [TARGET=cortex-m3] run   run it: torques and SysTick counts on stdout (semihosting)
# Needs gcc-arm-none-eabi and qemu-system-arm (Debian packages of those names).
HEADERS ?= .
CC      := arm-none-eabi-gcc
QEMU    := qemu-system-arm
HERE    := $(dir $(lastword $(MAKEFILE_LIST)))
TARGET  ?= cortex-m4f
ifeq ($(TARGET),cortex-m3)
CPU     := -mcpu=cortex-m3 -mthumb -mfloat-abi=soft
MACHINE := -machine mps2-an385 -cpu cortex-m3
else
CPU     := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
MACHINE := -machine mps2-an386 -cpu cortex-m4
endif
CFLAGS  := -std=c99 -Wall -Wextra -Werror -O2 $(CPU) \
           -ffreestanding -fno-builtin -fno-tree-loop-distribute-patterns -ffunction-sections -fdata-sections
LDFLAGS := -nostdlib -T $(HERE)mps2_an386.ld -Wl,--gc-sections
SOURCES := $(HERE)main.c $(HERE)startup.c $(HERE)semihost.c

.PHONY: all run FORCE
all: $(HEADERS)/fw.elf

# the target the last build was for: another TARGET rebuilds fw.elf
$(HEADERS)/target: FORCE
	@echo $(TARGET) | cmp -s - $@ || echo $(TARGET) > $@

$(HEADERS)/fw.elf: $(SOURCES) $(HEADERS)/arm.h $(HEADERS)/states.h $(HEADERS)/target
	$(CC) $(CFLAGS) -I$(HERE) -I$(HEADERS) $(SOURCES) $(LDFLAGS) -lgcc -o $@

run: $(HEADERS)/fw.elf
	timeout 120 $(QEMU) $(MACHINE) -nographic -monitor none -serial none \
	  -semihosting-config enable=on,target=native -icount shift=0 -kernel $<
