/* Output sections of every Cortex-M image. The board's memory.ld defines the
 * FLASH (code, read-only data, vector table at its origin) and RAM regions
 * and the default sizes, then includes this file.
 *
 * RAM, from its base:
 *   handler stack    __adp_handler_stack_size   main stack (MSP): exceptions
 *   guard            32 bytes                   MPU no-access (startup.S)
 *   thread stack     __adp_stack_size           process stack (PSP): main
 *   .data, .bss
 *   heap             __adp_heap_size            0 unless the image asks
 * Every region is reserved here, so an image whose data, stacks and heap do
 * not fit fails to link ("region `RAM' overflowed"). A thread-stack
 * overflow at run time hits the guard and ends in a MemManage report.
 *
 * Sizes are overridden per image with -Wl,--defsym=__adp_<name>_size=N.
 */
__adp_heap_size = DEFINED(__adp_heap_size) ? __adp_heap_size : 0;
__adp_handler_stack_size = DEFINED(__adp_handler_stack_size) ? __adp_handler_stack_size : 2K;

ENTRY(Reset_Handler)

SECTIONS
{
  .isr_vector ORIGIN(FLASH) :
  {
    KEEP(*(.isr_vector))
  } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    KEEP(*(.init))
    KEEP(*(.fini))
    . = ALIGN(4);
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  .preinit_array :
  {
    PROVIDE_HIDDEN(__preinit_array_start = .);
    KEEP(*(.preinit_array*))
    PROVIDE_HIDDEN(__preinit_array_end = .);
  } > FLASH
  .init_array :
  {
    PROVIDE_HIDDEN(__init_array_start = .);
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array*))
    PROVIDE_HIDDEN(__init_array_end = .);
  } > FLASH
  .fini_array :
  {
    PROVIDE_HIDDEN(__fini_array_start = .);
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array*))
    PROVIDE_HIDDEN(__fini_array_end = .);
  } > FLASH

  .stacks (NOLOAD) : ALIGN(32)
  {
    __adp_handler_stack_bottom = .;
    . += __adp_handler_stack_size;
    . = ALIGN(32);
    __adp_handler_stack_top = .;
    __adp_stack_guard = .;
    . += 32;
    __adp_stack_guard_end = .;
    __adp_stack_bottom = .;
    . += __adp_stack_size;
    . = ALIGN(8);
    __adp_stack_top = .;
  } > RAM

  .data : ALIGN(4)
  {
    __adp_data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __adp_data_end = .;
  } > RAM AT > FLASH
  __adp_data_load = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(4)
  {
    __adp_bss_start = .;
    __bss_start__ = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    __adp_bss_end = .;
    __bss_end__ = .;
  } > RAM

  .heap (NOLOAD) : ALIGN(8)
  {
    __adp_heap_start = .;
    PROVIDE(end = .);
    PROVIDE(__end__ = .);
    . += __adp_heap_size;
    __adp_heap_end = .;
  } > RAM

  __adp_ram_start = ORIGIN(RAM);
  __adp_ram_end = ORIGIN(RAM) + LENGTH(RAM);
  __adp_flash_start = ORIGIN(FLASH);
  __adp_flash_end = ORIGIN(FLASH) + LENGTH(FLASH);
}

ASSERT(ADDR(.isr_vector) == ORIGIN(FLASH), "the vector table must start the boot memory")
ASSERT(SIZEOF(.isr_vector) > 8, "no vector table linked (startup.S missing)")
ASSERT(__adp_stack_size >= 1K, "thread stack below 1 KiB")
ASSERT(__adp_stack_guard % 32 == 0, "MPU guard must be 32-byte aligned")
ASSERT(__adp_param_flash_start >= ORIGIN(RETAINED) &&
       __adp_param_flash_start + __adp_param_flash_size <= ORIGIN(RETAINED) + LENGTH(RETAINED),
       "the parameter flash must lie in the RETAINED region")
ASSERT(__adp_reset_record_start >= __adp_param_flash_start + __adp_param_flash_size &&
       __adp_reset_record_start + __adp_reset_record_size <= ORIGIN(RETAINED) + LENGTH(RETAINED),
       "the reset record must lie in the RETAINED region, after the parameter flash")
ASSERT(__adp_param_flash_size % __adp_param_flash_sector == 0, "the parameter flash is whole sectors")
