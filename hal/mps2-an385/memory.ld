/* Arm MPS2 with the AN385 FPGA image (Cortex-M3), as QEMU's mps2-an385
 * models it: code in ZBT SSRAM1 (4 MiB at 0x00000000, where the core fetches
 * its vector table), data in ZBT SSRAM2/3 (4 MiB at 0x20000000). */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

__adp_stack_size = DEFINED(__adp_stack_size) ? __adp_stack_size : 16K;

INCLUDE adp_cortex_m_sections.ld
