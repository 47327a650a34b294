// The firmware loop (src/firmware_loop.hpp) on QEMU's mps2-an500 (Cortex-M7): output through
// semihosting, per-step cost from the board's CMSDK timer 0 (a 25 MHz down-counter; under
// -icount shift=10 one instruction is exactly 25.6 ticks, see bench/README.md), and the stack's
// high-water mark at the end.
#include <cstdint>

#include "firmware_loop.hpp"
#include "semihosting.hpp"

std::uint32_t stack_high_water_bytes();

namespace {

volatile std::uint32_t* const kTimer0 = reinterpret_cast<volatile std::uint32_t*>(0x40000000u);

std::uint32_t timer_ticks() {
  return kTimer0[1];  // VALUE
}

firmware::State g_state;

}  // namespace

extern "C" int firmware_main() {
  kTimer0[0] = 0u;           // CTRL: stop
  kTimer0[2] = 0xFFFFFFFFu;  // RELOAD
  kTimer0[1] = 0xFFFFFFFFu;  // VALUE
  kTimer0[0] = 1u;           // CTRL: enable
  const firmware::Platform platform{semihosting::write, timer_ticks};
  const int rc = firmware::run(g_state, platform);
  char line[48] = "stack ";
  char* p = line + 6;
  p = firmware::detail::put_int(p, static_cast<long>(stack_high_water_bytes()));
  *p++ = '\n';
  *p = '\0';
  semihosting::write(line);
  return rc;
}
