# VM tests (label vm): real SocketCAN (vcan0) inside QEMU with Debian's kernel; see hil/vm.
granular_add_vm_test(vm.can_utils_loopback SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/can_utils_loopback.sh
                     TIMEOUT 60)
