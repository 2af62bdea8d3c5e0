# vivid, the kernel's virtual video test driver, through Fringe's V4L2 backend: discovery,
# formats, rates, sequence numbers and timestamps, vivid's dropped-buffer injection, bad
# requests, permissions and an unplug (the vivid "disconnect" control, last: it removes the node).
modprobe vivid n_devs=1 node_types=0x101 || { echo "vivid did not load"; exit 1; }
run() { chroot /host /usr/bin/env -i PATH=/usr/bin:/bin HOME=/tmp FRINGE_VM=1 "$@"; }
rc=0
run "$FRINGE_VM_BUILD/tests/test_vm_capture" --gtest_filter='Vivid.*' --gtest_color=no || rc=1
run "$FRINGE_VM_BUILD/tests/test_vm_capture" --gtest_filter='VividUnplug.*' --gtest_color=no || rc=1
rmmod vivid 2>/dev/null
exit $rc
