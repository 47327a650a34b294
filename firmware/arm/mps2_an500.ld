/* Memory map of QEMU's mps2-an500 board (a Cortex-M7): 4 MiB SSRAM1 at 0 holds the vector table,
   code and constants (the "flash" of this program: QEMU loads it from the ELF), 4 MiB SSRAM2/3 at
   0x20000000 holds .data, .bss and the stack. There is no heap section: malloc is not linked
   (the build wraps it to an undefined symbol). */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(reset_handler)
__stack_size = 64K;

SECTIONS
{
  .text :
  {
    KEEP(*(.vectors))
    *(.text*)
    KEEP(*(.init))
    KEEP(*(.fini))
  } > FLASH

  .rodata :
  {
    . = ALIGN(16);
    *(.rodata*)
    . = ALIGN(4);
  } > FLASH

  .ARM.exidx : { *(.ARM.exidx*) } > FLASH

  .init_array :
  {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  __data_load = LOADADDR(.data);
  .data : ALIGN(16)
  {
    __data_start = .;
    *(.data*)
    . = ALIGN(16);
    __data_end = .;
  } > RAM AT > FLASH

  .bss (NOLOAD) : ALIGN(16)
  {
    __bss_start = .;
    *(.bss*)
    *(COMMON)
    . = ALIGN(16);
    __bss_end = .;
  } > RAM

  .stack (NOLOAD) : ALIGN(8)
  {
    __stack_limit = .;
    . += __stack_size;
    __stack_top = .;
  } > RAM
}
