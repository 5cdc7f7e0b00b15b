/* QEMU mps2-an500 (Arm MPS2 FPGA image AN500, Cortex-M7). See README.md.
 *   0x00000000 .. 0x003fffff  ZBT SSRAM1, 4 MiB  (code; QEMU loads -kernel here)
 *   0x00400000 .. 0x007fffff  mirror of ZBT SSRAM1
 *   0x20000000 .. 0x203fffff  ZBT SSRAM2&3, 4 MiB (data)
 *   0x20400000 .. 0x207fffff  mirror of ZBT SSRAM2&3
 *   0x60000000 .. 0x60ffffff  PSRAM, 16 MiB (unused here)
 * SSRAM1 is RAM in QEMU, but we treat it as read-only "flash" so that the
 * text+rodata figure is what a real part would need in flash.
 */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
