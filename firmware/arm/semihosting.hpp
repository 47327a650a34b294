// ARM semihosting (the debug channel QEMU serves with -semihosting-config enable=on): text out
// with SYS_WRITE0 and the exit code with SYS_EXIT_EXTENDED. Formatting is the program's own
// (newlib's printf would allocate).
#pragma once

#include <cstdint>

namespace semihosting {

inline std::uint32_t call(std::uint32_t op, const void* arg) {
  register std::uint32_t r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

inline void write(const char* text) {
  call(0x04u, text);  // SYS_WRITE0
}

[[noreturn]] inline void exit(int code) {
  const std::uint32_t block[2] = {0x20026u, static_cast<std::uint32_t>(code)};  // ApplicationExit
  call(0x20u, block);                                                           // SYS_EXIT_EXTENDED
  for (;;) {
  }
}

}  // namespace semihosting
