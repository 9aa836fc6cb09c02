// The end-effector board's program on the STM32G474: brings up the clock and drivers,
// then runs the application and its CAN node in one cooperative main loop.
#include "board.hpp"
#include "granular/firmware/application.hpp"
#include "granular/firmware/can_node.hpp"

namespace {
using namespace granular;

stm32::MotorPwm pwm;
stm32::Fdcan can;
stm32::IndependentWatchdog watchdog;
stm32::CalibrationFlash calibration_flash;
stm32::Ads1220 adc;

firmware::ApplicationConfig board_config() {
  firmware::ApplicationConfig c;
  c.node_id = protocol::kDefaultNodeId;
  c.board_kind = protocol::BoardKind::stm32g474;
  return c;
}
}  // namespace

// Called by Reset_Handler (named so: ISO C++ forbids calling main from the program).
extern "C" void board_main() {
  stm32::clock_init_170mhz();
  stm32::time_init();
  const firmware::ResetCause cause = stm32::read_and_clear_reset_cause();
  pwm.init();
  pwm.set_duty(0.0F);
  can.init();
  adc.init();
  watchdog.start();

  static firmware::Application app(firmware::Hardware{pwm, can, watchdog, calibration_flash},
                                   board_config(), cause);
  static firmware::CanNode node(app, can);
  const std::uint64_t boot_us = stm32::micros();
  app.start(boot_us);
  node.start(boot_us);

  for (;;) {
    const std::uint64_t now_us = stm32::micros();
    std::int32_t counts = 0;
    std::uint64_t sample_us = 0;
    if (adc.poll(now_us, counts, sample_us)) app.on_adc_sample(counts, sample_us);
    protocol::CanFrame frame;
    while (can.receive(frame)) node.on_frame(frame, now_us);
    app.poll(now_us);
    node.poll(now_us);
  }
}
