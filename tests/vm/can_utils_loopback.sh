# Guest script (busybox sh, vcan0 up): proves the VM's SocketCAN with can-utils alone:
# a frame cansend writes on vcan0 is captured by candump.
candump -T 5000 -n 1 -L vcan0 > /tmp/cap.txt &
dump=$!
sleep 0.3
cansend vcan0 123#DEADBEEF || exit 1
wait $dump
cat /tmp/cap.txt
grep -q ' vcan0 123#DEADBEEF$' /tmp/cap.txt
