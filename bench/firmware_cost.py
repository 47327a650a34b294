#!/usr/bin/env python3
"""Cortex-M7 cost of the firmware loop (firmware/src/firmware_loop.hpp) under QEMU.

For each configuration ELF (1 synchronizer, 2 + actor, 3 whole chain) this reads the section sizes
(arm-none-eabi-size -A), runs the program under qemu-system-arm -M mps2-an500 with
-icount shift=10 (one guest instruction = 2^10 ns of virtual time; timer 0 runs at 25 MHz, so one
instruction is exactly 25.6 ticks), turns the per-step timer ticks into instructions, and reads
the stack high-water mark the program prints (painted stack). Instructions are not cycles.

usage: bench/firmware_cost.py <build-dir>   (after building firmware-arm-1..3)
"""
import statistics
import subprocess
import sys
from pathlib import Path

TICKS_PER_INSTRUCTION = 25.6
PERIOD_S = 1.0 / 60.0
CLOCK_HZ = 600e6
NAMES = {1: "synchronizer alone", 2: "synchronizer + actor (Eq. 7)",
         3: "whole chain: + reconstructor + human-phase estimator"}


def sizes(elf):
    out = subprocess.run(["arm-none-eabi-size", "-A", str(elf)], check=True,
                         capture_output=True, text=True).stdout
    s = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith("."):
            s[parts[0]] = int(parts[1])
    return s


def run(elf):
    cmd = ["qemu-system-arm", "-M", "mps2-an500", "-nographic", "-monitor", "none", "-serial",
           "none", "-semihosting-config", "enable=on,target=native",
           "-icount", "shift=10,align=off,sleep=off", "-kernel", str(elf)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    text = p.stdout + p.stderr
    if p.returncode != 0:
        sys.exit(f"{elf}: QEMU exit {p.returncode}\n{text[-2000:]}")
    ticks, stack = [], None
    for line in text.splitlines():
        if line.startswith("n "):
            ticks.append(int(line.split()[2]))
        elif line.startswith("stack "):
            stack = int(line.split()[1])
    return [t / TICKS_PER_INSTRUCTION for t in ticks], stack


def main():
    build = Path(sys.argv[1] if len(sys.argv) > 1 else "build")
    rows = []
    for config in (1, 2, 3):
        elf = build / "firmware" / f"arm-config{config}" / "firmware.elf"
        s = sizes(elf)
        instr, stack = run(elf)
        med, worst = statistics.median(instr), max(instr)
        rows.append((config, s, med, worst, stack))
    print("| configuration | .text B | .rodata B | .data + .bss B | stack high-water B | "
          "instructions/step median | worst | worst at 600 MHz, 1 instr/cycle | share of 16.7 ms |")
    print("|---|---|---|---|---|---|---|---|---|")
    for config, s, med, worst, stack in rows:
        ram = s.get(".data", 0) + s.get(".bss", 0)
        t_us = worst / CLOCK_HZ * 1e6
        print(f"| {config}: {NAMES[config]} | {s.get('.text', 0):,} | {s.get('.rodata', 0):,} | "
              f"{ram:,} | {stack:,} | {med:,.0f} | {worst:,.0f} | {t_us:,.0f} us | "
              f"{100 * worst / CLOCK_HZ / PERIOD_S:.2f} % |")


if __name__ == "__main__":
    main()
