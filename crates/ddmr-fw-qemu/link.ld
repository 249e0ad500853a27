/* QEMU mps2-an386: 4 MiB SSRAM at 0x0 (code), 4 MiB at 0x20000000 (data).
   QEMU loads every ELF segment at its own address and zeroes RAM, so .data
   and .bss live in RAM without a copy loop (enough for an emulator run). */
MEMORY
{
  CODE : ORIGIN = 0x00000000, LENGTH = 4M
  RAM  : ORIGIN = 0x20000000, LENGTH = 4M
}
ENTRY(reset);
SECTIONS
{
  .vector_table ORIGIN(CODE) :
  {
    LONG(ORIGIN(RAM) + LENGTH(RAM));
    KEEP(*(.vector_table));
  } > CODE
  .text : { *(.text .text.*); } > CODE
  .rodata : { *(.rodata .rodata.*); } > CODE
  .data : { *(.data .data.*); } > RAM
  .bss (NOLOAD) : { *(.bss .bss.* COMMON); } > RAM
  /DISCARD/ : { *(.ARM.exidx .ARM.exidx.* .ARM.extab.*); }
}
