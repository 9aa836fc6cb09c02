# The hardware cell against the HIL rig across processes (label hil).
granular_add_gtest(test_hardware_cell_on_rig SOURCES test_hardware_cell_on_rig.cpp
                   LIBS granular::hardware granular::rig_cli granular::rig_link granular::can
                   LABELS hil TIMEOUT 120)
add_dependencies(test_hardware_cell_on_rig granular-rig-world granular-rig-mcu granular-rig-robot
                 granular-rig-camera)
