// Start-up for QEMU mps2-an386 (Cortex-M4F): vector table, reset handler (copy .data,
// zero .bss, enable the FPU, semihosting I/O, static constructors), exit(main()) so the
// test result becomes QEMU's exit code (semihosting).
#include <cstdint>
#include <cstdlib>

extern "C" {
extern std::uint32_t _stack_top, _data_load, _data_start, _data_end, _bss_start, _bss_end;
void initialise_monitor_handles();
void __libc_init_array();
int main();
void _init() {}
void _fini() {}
[[noreturn]] void Reset_Handler();
[[noreturn]] void Fault_Handler();
}

namespace {
using Handler = void (*)();
}

extern "C" [[noreturn]] void Reset_Handler() {
  std::uint32_t* source = &_data_load;
  for (std::uint32_t* d = &_data_start; d < &_data_end;) *d++ = *source++;
  for (std::uint32_t* b = &_bss_start; b < &_bss_end;) *b++ = 0;
  // CPACR: full access to CP10 and CP11 (the FPU) before any floating-point instruction.
  *reinterpret_cast<volatile std::uint32_t*>(0xE000ED88U) |= (0xFU << 20);
  __asm volatile("dsb\n isb" ::: "memory");
  initialise_monitor_handles();
  __libc_init_array();
  std::exit(main());
}

extern "C" [[noreturn]] void Fault_Handler() {
  // A hard fault in a test: report it through semihosting as a failure exit.
  std::exit(100);
}

__attribute__((section(".isr_vector"), used)) const Handler kVectorTable[16] = {
    reinterpret_cast<Handler>(&_stack_top),
    Reset_Handler,
    Fault_Handler,  // NMI
    Fault_Handler,  // HardFault
    Fault_Handler,  // MemManage
    Fault_Handler,  // BusFault
    Fault_Handler,  // UsageFault
    nullptr,
    nullptr,
    nullptr,
    nullptr,
    Fault_Handler,  // SVCall
    Fault_Handler,  // DebugMon
    nullptr,
    Fault_Handler,  // PendSV
    Fault_Handler,  // SysTick
};
