# VM tests (label vm): real SocketCAN (vcan0) inside QEMU with Debian's kernel; see hil/vm.
granular_add_vm_test(vm.can_utils_loopback SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/can_utils_loopback.sh
                     TIMEOUT 60)

# The rig's board tests with the host's SocketCanBus on vcan0.
granular_add_vm_test(vm.rig_socketcan SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/rig_socketcan.sh
                     TARGETS granular-rig-world granular-rig-mcu test_rig_board
                     FILES ${PROJECT_SOURCE_DIR}/hil/world/materials=/opt/materials
                     TIMEOUT 110)
# can-utils (a peer no one here wrote) against the simulated MCU; the capture is decoded
# on the host with the DBC.
granular_add_vm_test(vm.rig_can_utils SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/rig_can_utils.sh
                     TARGETS granular-rig-world granular-rig-mcu
                     FILES ${PROJECT_SOURCE_DIR}/hil/world/materials=/opt/materials
                     CHECK /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_rig_capture.py
                           ${PROJECT_SOURCE_DIR}/shared/granular.dbc ${GRANULAR_VM_DIR}
                     TIMEOUT 90)
