/* Arm MPS2 with the AN385 FPGA image (Cortex-M3), as QEMU's mps2-an385
 * models it: code in ZBT SSRAM1 (4 MiB at 0x00000000, where the core fetches
 * its vector table), data in ZBT SSRAM2/3 (4 MiB at 0x20000000, the top 64 KiB kept
 * across resets). */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M - 64K
  /* The top 64 KiB of SSRAM2/3: memory a reset leaves as it was. No section
   * is placed here, so no ELF segment loads it (QEMU copies every loaded
   * segment again on a reset) and the startup does not zero it. */
  RETAINED (rw) : ORIGIN = 0x203F0000, LENGTH = 64K
}

/* In RETAINED: the emulated NOR flash of the parameter slots (4 KiB
 * sectors) and the record of the last reset (hal/cortex-m/retained.hpp). */
__adp_param_flash_start = ORIGIN(RETAINED);
__adp_param_flash_size = 32K;
__adp_param_flash_sector = 4K;
__adp_reset_record_start = ORIGIN(RETAINED) + 32K;
__adp_reset_record_size = 1K;

__adp_stack_size = DEFINED(__adp_stack_size) ? __adp_stack_size : 16K;

INCLUDE adp_cortex_m_sections.ld
