# vimc, the kernel's virtual media-controller camera (sensor -> debayer -> scaler -> capture),
# through Fringe's V4L2 backend once media-ctl has set the pipeline's formats, and through
# libcamera (its vimc pipeline handler does the set-up itself; it needs a udev database, faked
# here the way udev would mark each device initialised).
modprobe vimc || { echo "vimc did not load"; exit 1; }
run() { in-host "$@"; }
mkdir -p /host/run/udev/data
for d in /sys/class/video4linux/* /sys/bus/media/devices/*; do
  [ -f "$d/dev" ] && echo "I:$(date +%s)000000" > "/host/run/udev/data/c$(cat "$d/dev")"
done
rc=0
run "$FRINGE_VM_BUILD/tests/test_vm_capture" --gtest_filter="Vimc.*:Libcamera.*" --gtest_color=no || rc=1
rmmod vimc 2>/dev/null
exit $rc
