#pragma once
// FDCAN registers and message RAM layout (RM0440 section 44). Classic CAN only.
#include "mmio.hpp"

namespace granular::stm32 {

struct FdcanRegisters {
  reg32 CREL, ENDN, reserved0, DBTP, TEST, RWD, CCCR, NBTP, TSCC, TSCV, TOCC, TOCV, reserved1[4],
      ECR, PSR, TDCR, reserved2, IR, IE, ILS, ILE, reserved3[8], RXGFC, XIDAM, HPMS, reserved4,
      RXF0S, RXF0A, RXF1S, RXF1A, reserved5[8], TXBC, TXFQS, TXBRP, TXBAR, TXBCR, TXBTO, TXBCF,
      TXBTIE, TXBCIE, TXEFS, TXEFA, reserved6[5], CKDIV;
};
static_assert(sizeof(FdcanRegisters) == 0x104);
inline FdcanRegisters& FDCAN1() {
  return peripheral<FdcanRegisters>(0x40006400U);
}

namespace fdcan {
inline constexpr std::uint32_t CCCR_INIT = 1U << 0, CCCR_CCE = 1U << 1, CCCR_DAR = 1U << 6;
inline constexpr std::uint32_t PSR_BO = 1U << 7, PSR_EP = 1U << 5;
inline constexpr unsigned NBTP_NSJW_SHIFT = 25, NBTP_NBRP_SHIFT = 16, NBTP_NTSEG1_SHIFT = 8,
                          NBTP_NTSEG2_SHIFT = 0;
inline constexpr std::uint32_t RXGFC_RRFS = 1U << 1, RXGFC_RRFE = 1U << 0;
inline constexpr std::uint32_t RXF0S_F0FL_MASK = 0xFU;
inline constexpr unsigned RXF0S_F0GI_SHIFT = 8;
inline constexpr std::uint32_t TXFQS_TFQF = 1U << 21;
inline constexpr unsigned TXFQS_TFQPI_SHIFT = 16;
// Message RAM of FDCAN1 (fixed layout on the G4): filters, 3 RX FIFO0 / FIFO1 elements,
// TX event FIFO, 3 TX buffers; elements of 18 words.
inline constexpr std::uintptr_t kMessageRam = 0x4000A400U;
inline constexpr std::uintptr_t kRxFifo0 = kMessageRam + 0x0B0U;
inline constexpr std::uintptr_t kTxBuffers = kMessageRam + 0x278U;
inline constexpr std::uintptr_t kElementBytes = 72U;
inline constexpr std::uint32_t kMessageRamWords = 212U;
}  // namespace fdcan

}  // namespace granular::stm32
