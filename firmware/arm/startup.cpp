// Start-up for the Cortex-M7 of QEMU's mps2-an500: a minimal vector table and a reset handler that
// copies .data, zeroes .bss, paints the stack (to measure its high-water mark), enables the FPU
// (CPACR CP10/CP11 full access), runs the static constructors, calls firmware_main and exits
// through semihosting with its return value.
#include <cstdint>
#include <new>

#include "semihosting.hpp"

extern "C" {
extern std::uint32_t __data_load, __data_start, __data_end, __bss_start, __bss_end;
extern std::uint32_t __stack_limit, __stack_top;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int firmware_main();
void reset_handler();
void fault_handler();
}

extern "C" void fault_handler() {
  semihosting::write("fault: hard fault or unexpected exception\n");
  semihosting::exit(99);
}

// Initial stack pointer, reset, NMI, HardFault, MemManage, BusFault, UsageFault.
__attribute__((section(".vectors"), used)) void (*const g_vectors[7])() = {
    reinterpret_cast<void (*)()>(&__stack_top),
    reset_handler,
    fault_handler,
    fault_handler,
    fault_handler,
    fault_handler,
    fault_handler};

extern "C" __attribute__((noreturn)) void reset_handler() {
  for (std::uint32_t *src = &__data_load, *dst = &__data_start; dst < &__data_end;) *dst++ = *src++;
  for (std::uint32_t* dst = &__bss_start; dst < &__bss_end;) *dst++ = 0u;
  // Paint the stack below the current frame, for the high-water mark (firmware::stack_used()).
  std::uint32_t* sp;
  asm volatile("mov %0, sp" : "=r"(sp));
  for (std::uint32_t* p = &__stack_limit; p < sp - 16; ++p) *p = 0xdeadbeefu;
  volatile std::uint32_t* const cpacr = reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u);
  *cpacr |= (0xFu << 20);
  asm volatile("dsb\n\tisb" ::: "memory");
  for (void (**f)() = __init_array_start; f < __init_array_end; ++f) (*f)();
  semihosting::exit(firmware_main());
}

// Bytes of stack ever used: the painted words no longer 0xdeadbeef, from the bottom.
std::uint32_t stack_high_water_bytes() {
  const std::uint32_t* p = &__stack_limit;
  while (p < &__stack_top && *p == 0xdeadbeefu) ++p;
  return static_cast<std::uint32_t>(reinterpret_cast<const char*>(&__stack_top) -
                                    reinterpret_cast<const char*>(p));
}

// No static destructor ever runs (the program ends through semihosting), but the compiler
// registers them against __dso_handle.
extern "C" {
void* __dso_handle = nullptr;
}

// The reconstructor's owning path (load(), never called here) deletes its heap weights; bind()
// leaves those pointers null, so these are never called. If one were, the program stops with 98.
[[noreturn]] static void heap_used() {
  semihosting::write("fault: heap used (97/98)\n");
  semihosting::exit(98);
}
void operator delete(void*) noexcept {
  heap_used();
}
void operator delete(void*, unsigned int) noexcept {
  heap_used();
}
void operator delete(void*, std::align_val_t) noexcept {
  heap_used();
}
void operator delete(void*, unsigned int, std::align_val_t) noexcept {
  heap_used();
}

#if PHASESYNC_FIRMWARE_TRAP_MALLOC
// Configuration 3 only: Eigen's matrix-matrix kernel (the reconstructor's fixed-size products)
// references malloc in a fallback branch for buffers too large for the stack, which fixed-size
// products never take. Instead of failing the link, malloc and friends stop the program with 97,
// and the run shows they are never called. Configurations 1 and 2 link without any allocator.
extern "C" {
void* __wrap_malloc(unsigned int) {
  heap_used();
}
void __wrap_free(void*) {
  heap_used();
}
void* __wrap_calloc(unsigned int, unsigned int) {
  heap_used();
}
void* __wrap_realloc(void*, unsigned int) {
  heap_used();
}
}
#endif
