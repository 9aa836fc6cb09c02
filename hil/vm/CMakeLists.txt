# hil/vm: real SocketCAN inside a QEMU VM running Debian's kernel.
#
# Nothing here is built by default and the kernel is never in the source tree: the CTest
# fixture test `vm.fetch_kernel` (label vm) fetches Debian's kernel package with
# `apt-get download` into ${GRANULAR_VM_KERNEL_DIR} (once; later runs reuse it), and every
# VM test declared with granular_add_vm_test() requires that fixture. `cmake --build
# --preset host --target vm-kernel` fetches it by hand.
set(GRANULAR_VM_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "hil/vm scripts")
set(GRANULAR_VM_KERNEL_DIR ${PROJECT_BINARY_DIR}/vm/kernel CACHE INTERNAL "fetched VM kernel")

add_custom_target(vm-kernel
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fetch-kernel.sh ${GRANULAR_VM_KERNEL_DIR}
  COMMENT "Fetching Debian's kernel package for the SocketCAN VM"
  USES_TERMINAL)

add_test(NAME vm.fetch_kernel
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/fetch-kernel.sh ${GRANULAR_VM_KERNEL_DIR})
set_tests_properties(vm.fetch_kernel PROPERTIES LABELS vm FIXTURES_SETUP granular_vm_kernel
                     TIMEOUT 300)

# granular_add_vm_test(NAME SCRIPT file.sh [TARGETS exe...] [FILES src=dest...]
#                      [TIMEOUT s] [EXPECT_FILES name...] [CHECK cmd...])
# Boots the VM with the script as its test (see run-vm.sh), the targets' executables in
# /opt/bin, the files copied in. The test passes when the guest script exits 0; then, if
# CHECK is given, that command runs on the host with the VM's work dir as its last argument
# (for checks of files the guest printed to its console).
function(granular_add_vm_test name)
  cmake_parse_arguments(ARG "" "SCRIPT;TIMEOUT" "TARGETS;FILES;CHECK" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 100)
  endif()
  math(EXPR vm_timeout "${ARG_TIMEOUT} - 10")
  set(work ${PROJECT_BINARY_DIR}/vm/work/${name})
  set(args --kernel ${GRANULAR_VM_KERNEL_DIR} --work ${work} --script ${ARG_SCRIPT}
           --timeout ${vm_timeout})
  foreach(t IN LISTS ARG_TARGETS)
    list(APPEND args --bin $<TARGET_FILE:${t}>)
  endforeach()
  foreach(f IN LISTS ARG_FILES)
    list(APPEND args --file ${f})
  endforeach()
  set(check_args)
  if(ARG_CHECK)
    set(check_args --check ${ARG_CHECK})
  endif()
  add_test(NAME ${name}
           COMMAND ${GRANULAR_VM_DIR}/vm-test.sh ${args} ${check_args})
  set_tests_properties(${name} PROPERTIES LABELS vm FIXTURES_REQUIRED granular_vm_kernel
                       TIMEOUT ${ARG_TIMEOUT} RESOURCE_LOCK granular_vm)
endfunction()
