# Guest script (busybox sh, vcan0 up): can-utils, a peer no one here wrote, against the
# simulated board of the rig on real SocketCAN. The capture is printed to the console and
# decoded on the host with shared/granular.dbc (check_rig_capture.py):
#   - cansend IdentityRequest (seq 0x2A)        -> Identity + Ack
#   - cansend HostHeartbeat (actuators enabled) + VibrateContinuous (seq 7, 40 %, 5 s)
#                                               -> Ack ok, heartbeat shows vibrating
#   - the host heartbeat stops                  -> Emergency heartbeat_lost, failsafe
#   - telemetry throughout (ScaleTelemetry)
export GRANULAR_MATERIALS_DIR=/opt/materials
granular-rig-world --link /tmp/world.link --ready-file /tmp/world.ready > /tmp/world.log 2>&1 &
world=$!
granular-rig-mcu --link /tmp/world.link --can socketcan:vcan0 --node-id 1 \
  --ready-file /tmp/ready > /tmp/rig.log 2>&1 &
rig=$!
i=0
while [ ! -f /tmp/ready ]; do
  i=$((i + 1))
  if [ $i -gt 300 ] || ! kill -0 $rig 2>/dev/null; then
    echo "rig did not start"; cat /tmp/world.log /tmp/rig.log; exit 1
  fi
  sleep 0.1
done
echo "rig ready"
candump -L -T 3000 vcan0 > /tmp/capture.log &
dump=$!
sleep 1
cansend vcan0 191#2A
sleep 0.3
# HostHeartbeat (active, actuators enabled) every 50 ms for 2 s from cangen (a cansend per
# frame is too slow under TCG for the board's 200 ms heartbeat timeout).
cangen vcan0 -I 031 -L 8 -D 0101000000000000 -g 50 -n 40 &
beat=$!
sleep 0.6
cansend vcan0 151#07288813
wait $beat
# Silence: the board must trip its failsafe within 300 ms; candump ends 3 s after the
# last frame it sees, and the board keeps sending, so stop it after 1.5 s.
sleep 1.5
kill $dump
wait $dump 2>/dev/null
kill $rig
wait $rig
rig_status=$?
kill $world
wait $world
world_status=$?
echo "mcu exit status $rig_status, world exit status $world_status"
cat /tmp/rig.log
echo "GRANULAR-VM-FILE-BEGIN capture.log"
cat /tmp/capture.log
echo "GRANULAR-VM-FILE-END capture.log"
lines=$(wc -l < /tmp/capture.log)
echo "captured $lines frames"
[ "$lines" -gt 20 ] && [ "$rig_status" = 0 ] && [ "$world_status" = 0 ]
