/* STM32G474RE: 512 KiB flash at 0x08000000 (the last 2 KiB page holds the calibration),
   128 KiB SRAM (SRAM1+SRAM2 contiguous at 0x20000000). The image must stay below 64 KiB
   of flash and 16 KiB of RAM (checked by the firmware_image_limits test). */
ENTRY(Reset_Handler)
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 510K
  CALIB (r)   : ORIGIN = 0x0807F800, LENGTH = 2K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}
_stack_size = 4K;
SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
  .text : { *(.text*) *(.rodata*) . = ALIGN(4); } > FLASH
  .ARM.exidx : { *(.ARM.exidx*) } > FLASH
  .init_array : { __init_array_start = .; KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array*)) __init_array_end = .; } > FLASH
  _data_load = LOADADDR(.data);
  .data : { . = ALIGN(4); _data_start = .; *(.data*) . = ALIGN(4); _data_end = .; } > RAM AT > FLASH
  .bss (NOLOAD) : { . = ALIGN(4); _bss_start = .; *(.bss*) *(COMMON) . = ALIGN(4); _bss_end = .; } > RAM
  .stack (NOLOAD) : { . = ALIGN(8); . += _stack_size; _stack_top = .; } > RAM
  _calibration_page = ORIGIN(CALIB);
  /DISCARD/ : { *(.ARM.attributes) }
}
