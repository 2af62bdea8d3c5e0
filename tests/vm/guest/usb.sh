# USB: Fringe's sync controller link (libusb, usbfs) against fringe-sync-gadget (configfs,
# FunctionFS) across dummy_hcd, Linux's loopback USB host+device controller; gpio-sim gives the
# gadget real GPIO lines (chardev, edge events). The test binary starts and stops the gadget
# itself, unbinds/rebinds it for the unplug test and drives the simulated lines.
for m in dummy_hcd libcomposite usb_f_fs gpio-sim; do
  modprobe $m || { echo "$m did not load"; exit 1; }
done
# The chroot sees /host/sys, a bind of /sys without its submounts: configfs goes there.
mount -t configfs none /host/sys/kernel/config || { echo "configfs did not mount"; exit 1; }
ls /host/sys/class/udc
run() { in-host "$@"; }
rc=0
run "$FRINGE_VM_BUILD/tests/test_vm_sync" --gtest_color=no || rc=1
umount /host/sys/kernel/config
exit $rc
