# host/: the cell PC program `granular` and its libraries. The libraries depend on shared/ and
# Debian libraries, never on firmware internals or on hil/. host/cli is the composition root:
# the one place that links host and hil together (the simulated cell and the rig's commands).
add_subdirectory(common)
add_subdirectory(can)
add_subdirectory(endeffector)
add_subdirectory(balance)
add_subdirectory(gpr)
add_subdirectory(motion)
add_subdirectory(egm)
add_subdirectory(perception)
add_subdirectory(store)
add_subdirectory(supervisor)
add_subdirectory(adapters)
add_subdirectory(hardware)
add_subdirectory(server)
add_subdirectory(eval)
add_subdirectory(cli)
