# v4l2loopback: the virtual rig's fringe frames written into a real V4L2 device node by a
# producer, captured by `fringe run --camera` through the kernel, decoded and checked against
# the rig's ground truth.
modprobe v4l2loopback devices=2 video_nr=40,41 exclusive_caps=0,0 card_label=fringe-loopback,fringe-loopback-mjpeg ||
  { echo "v4l2loopback did not load"; exit 1; }
run() { in-host "$@"; }
rc=0
run "$FRINGE_VM_BUILD/tests/test_vm_capture" --gtest_filter='Loopback.*' --gtest_color=no || rc=1
rmmod v4l2loopback 2>/dev/null
exit $rc
