# The hardware cell against the HIL rig across processes (label hil).
granular_add_gtest(test_hardware_cell_on_rig SOURCES test_hardware_cell_on_rig.cpp
                   LIBS granular::hardware granular::rig_cli granular::rig_link granular::can
                        granular::balance_sim granular::egm
                   LABELS hil TIMEOUT 120)
add_dependencies(test_hardware_cell_on_rig granular-rig-world granular-rig-mcu granular-rig-robot
                 granular-rig-camera)
# The controller's side the product ships (host/hardware/controller: RAPID module, SIO.cfg,
# MOC.cfg) against the example cell file and the host's constants (label unit).
granular_add_gtest(test_hardware_controller SOURCES test_controller_config.cpp
                   LIBS granular::supervisor granular::motion granular::common
                   LABELS unit)
