# Guest script (busybox sh, vcan0 up): can-utils, a peer no one here wrote, against the
# simulated board of the rig on real SocketCAN. The capture is printed to the console and
# decoded on the host with shared/granular.dbc (check_rig_capture.py):
#   - cansend IdentityRequest (seq 0x2A)        -> Identity + Ack
#   - cansend HostHeartbeat (actuators enabled) + VibrateContinuous (seq 7, 50 %, 5 s)
#                                               -> Ack ok, heartbeat shows vibrating
#   - the host heartbeat stops                  -> Emergency heartbeat_lost, failsafe
#   - telemetry throughout (ScaleTelemetry)
granular-rig-nocam --can socketcan:vcan0 --node-id 1 --egm-host-port 6510 \
  --ready-file /tmp/ready > /tmp/rig.log 2>&1 &
rig=$!
i=0
while [ ! -f /tmp/ready ]; do
  i=$((i + 1))
  if [ $i -gt 300 ] || ! kill -0 $rig 2>/dev/null; then
    echo "rig did not start"; cat /tmp/rig.log; exit 1
  fi
  sleep 0.1
done
echo "rig ready"
candump -L -T 3000 vcan0 > /tmp/capture.log &
dump=$!
sleep 1
cansend vcan0 191#2A
sleep 0.3
# HostHeartbeat: active, actuators enabled; repeated every 100 ms for 1 s.
n=0
while [ $n -lt 10 ]; do
  cansend vcan0 031#0101000000000000
  if [ $n = 2 ]; then cansend vcan0 151#07328813; fi
  sleep 0.1
  n=$((n + 1))
done
# Silence: the board must trip its failsafe within 300 ms; candump ends 3 s after the
# last frame it sees, and the board keeps sending, so stop it after 1.5 s.
sleep 1.5
kill $dump
wait $dump 2>/dev/null
kill $rig
wait $rig
rig_status=$?
echo "rig exit status $rig_status"
echo "GRANULAR-VM-FILE-BEGIN capture.log"
cat /tmp/capture.log
echo "GRANULAR-VM-FILE-END capture.log"
lines=$(wc -l < /tmp/capture.log)
echo "captured $lines frames"
[ "$lines" -gt 20 ] && [ "$rig_status" = 0 ]
