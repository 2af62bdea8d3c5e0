# vivid, the kernel's virtual video test driver, through Fringe's V4L2 backend: discovery,
# formats, rates, sequence numbers and timestamps, vivid's dropped-buffer injection, bad
# requests, permissions, an unplug (the vivid "disconnect" control: it removes the node), and a
# replug (vivid reloaded while `fringe run --camera-reconnect` waits for it).
load() { modprobe vivid n_devs=1 node_types=0x101 || { echo "vivid did not load"; exit 1; }; }
run() { in-host "$@"; }
tests="$FRINGE_VM_BUILD/tests/test_vm_capture --gtest_color=no"
load
rc=0
run $tests --gtest_filter='Vivid.*' || rc=1
run $tests --gtest_filter='VividUnplug.ADisconnect*' || rc=1
rmmod vivid
load
# The replug: when the test asks (a file in the shared /tmp), vivid is unloaded once the
# unplugged device is let go, and loaded again.
(
  while [ ! -e /host/tmp/fringe-replug ]; do usleep 100000; done
  n=0
  while ! rmmod vivid 2>/dev/null; do n=$((n + 1)); [ $n -gt 100 ] && break; usleep 100000; done
  load
  touch /host/tmp/fringe-replugged
) &
replugger=$!
run $tests --gtest_filter='VividUnplug.Reconnects*' || rc=1
kill $replugger 2>/dev/null
rmmod vivid 2>/dev/null
exit $rc
