#!/bin/sh
# A test driver for kinedec's fault handling: 2 joints; answers the identity pose to the
# first GOOD movements, then misbehaves at movement GOOD as MODE says (orphan: dies leaving a
# process that holds its stdout open; linger: never misbehaves, but stays after stdin closes).
# usage: faulty.sh MODE GOOD
mode=$1
good=$2
case $mode in
  hello-version) echo '{"kinedec_driver": 2, "dof": 2}'; exit 0 ;;
  hello-garbage) echo 'Robot driver v0.3 starting'; sleep 5; exit 0 ;;
  hello-exit) echo 'cannot open /dev/ttyUSB0' >&2; exit 4 ;;
esac
echo '{"kinedec_driver": 1, "name": "faulty", "dof": 2, "limits": [[-1, 1], [-1, 1]]}'
n=0
while read -r line; do
  id=$(echo "$line" | sed 's/.*"id":\([0-9]*\).*/\1/')
  if [ "$n" -lt "$good" ]; then
    echo "{\"id\": $id, \"pose\": [[1,0,0,0.5],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}"
  else
    case $mode in
      garbage) echo 'moving to target...' ;;
      wrong-id) echo "{\"id\": $((id + 1)), \"pose\": [[1,0,0,0.5],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}" ;;
      nan) echo "{\"id\": $id, \"pose\": [[1,0,0,NaN],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}" ;;
      bad-rotation) echo "{\"id\": $id, \"pose\": [[1,0.1,0,0.5],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}" ;;
      bottom-row) echo "{\"id\": $id, \"pose\": [[1,0,0,0.5],[0,1,0,0],[0,0,1,0],[0,0,1,1]]}" ;;
      refuse) echo "{\"id\": $id, \"error\": \"no marker visible\"}" ;;
      sleep) sleep 30 ;;
      exit) echo 'servo 2: overcurrent, shutting down' >&2; exit 3 ;;
      orphan) sleep 30 2>/dev/null & echo 'controller lost, helper left running' >&2; exit 3 ;;
    esac
  fi
  n=$((n + 1))
done
# linger: every movement answered, but the driver does not exit when its stdin is closed.
[ "$mode" = linger ] && exec sleep 30
exit 0
