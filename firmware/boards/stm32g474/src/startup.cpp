// STM32G474 start-up: vector table (core exceptions + the interrupts used), reset handler
// (copy .data, zero .bss, FPU on, static constructors, board_main). No C library start files.
#include <cstdint>
#include <utility>

extern "C" {
extern std::uint32_t _stack_top, _data_load, _data_start, _data_end, _bss_start, _bss_end;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
void board_main();
[[noreturn]] void Reset_Handler();
void Default_Handler();
void EXTI0_IRQHandler();
// A pure virtual call is a bug: stop here (the watchdog resets the board).
void __cxa_pure_virtual() {
  for (;;) {
  }
}
}

extern "C" [[noreturn]] void Reset_Handler() {
  std::uint32_t* source = &_data_load;
  for (std::uint32_t* d = &_data_start; d < &_data_end;) *d++ = *source++;
  for (std::uint32_t* b = &_bss_start; b < &_bss_end;) *b++ = 0;
  *reinterpret_cast<volatile std::uint32_t*>(0xE000ED88U) |= (0xFU << 20);  // CPACR: FPU
  __asm volatile("dsb\n isb" ::: "memory");
  for (void (**f)() = __init_array_start; f < __init_array_end; ++f) (*f)();
  board_main();
  for (;;) {
  }
}

extern "C" void Default_Handler() {
  for (;;) {  // unexpected interrupt or fault: hang, the IWDG resets the MCU
  }
}

namespace {
using Handler = void (*)();
constexpr int kVectors = 16 + 102;  // core + STM32G474 interrupts
constexpr int kExti0 = 16 + 6;

struct VectorTable {
  Handler entries[kVectors];
};

constexpr VectorTable make_table() {
  VectorTable t{};
  for (Handler& h : t.entries) h = Default_Handler;
  t.entries[0] = nullptr;  // replaced below by the stack top (not a constant expression)
  t.entries[1] = Reset_Handler;
  t.entries[7] = t.entries[8] = t.entries[9] = t.entries[10] = t.entries[13] = nullptr;
  t.entries[kExti0] = EXTI0_IRQHandler;
  return t;
}
}  // namespace

// The first entry is the initial stack pointer; the rest come from make_table().
struct FullTable {
  std::uint32_t* stack_top;
  Handler handlers[kVectors - 1];
};

namespace {
constexpr VectorTable kTable = make_table();
template <int... I>
constexpr FullTable build(std::uint32_t* top, std::integer_sequence<int, I...>) {
  return FullTable{top, {kTable.entries[I + 1]...}};
}
}  // namespace

__attribute__((section(".isr_vector"), used)) const FullTable kVectorTable =
    build(&_stack_top, std::make_integer_sequence<int, kVectors - 1>{});
