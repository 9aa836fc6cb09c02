# Guest script (busybox sh, vcan0 up): the HIL rig's board tests over real SocketCAN. The
# same test binary as `ctest -L hil` on the host (tests/rig/test_rig_board), with the bus
# switched to socketcan:vcan0: the rig's simulated MCU joins vcan0 through the host's
# SocketCanBus, and so do the test's host client and bus monitor.
export GRANULAR_RIG_TEST_CAN=socketcan:vcan0
export GRANULAR_RIG_PROGRAMS=/opt/bin
export GRANULAR_RIG_TEST_DIR=/tmp/rigs
export GRANULAR_MATERIALS_DIR=/opt/materials
test_rig_board --gtest_filter='Rig.StartsServesOverCanAndStopsCleanly:Rig.TheHostsClientConnectsTaresAndDrivesTheMotor:Rig.HeartbeatFailsafeTripsWhenTheHostGoesSilent'
rc=$?
if [ $rc != 0 ]; then
  for f in /tmp/rigs/*/*.log; do echo "== $f"; tail -20 "$f"; done
fi
exit $rc
