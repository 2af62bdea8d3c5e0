// A build configured without libcamera (it was not found): libcamera cameras are left out, and
// asking for one says so in one line. The V4L2 backend still reaches most of the same cameras.
#include "fringe/capture/libcamera_camera.h"

namespace fringe::capture {
namespace {

Status absent() {
  return notFound(
      "this build of Fringe has no libcamera cameras (libcamera was not found when it was "
      "configured: install libcamera-dev and build again, or use --camera v4l2:/dev/videoN)");
}

}  // namespace

Result<std::vector<LibcameraInfo>> listLibcameraCameras() {
  return absent();
}

Result<std::unique_ptr<LibcameraCamera>> LibcameraCamera::open(const LibcameraOptions& options) {
  if (const auto problems = options.check(); !problems.empty())
    return invalidArgument(joinProblems(problems));
  return absent();
}

}  // namespace fringe::capture
