// Files that appear whole or not at all. Writers write to a temporary name in the target's
// folder; commit() flushes it to disk (fsync) and renames it over the final name, so a crash,
// a full disk or a kill never leaves a partial file under the final name. An AtomicOutput that
// is destroyed uncommitted removes its temporary file.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "fringe/core/result.h"

namespace fringe::io {

class AtomicOutput {
 public:
  explicit AtomicOutput(std::string final_path);
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  AtomicOutput(AtomicOutput&& other) noexcept;
  AtomicOutput& operator=(AtomicOutput&&) = delete;
  ~AtomicOutput();

  const std::string& finalPath() const { return final_path_; }
  // Where the writer puts the bytes; in the same folder, so the rename cannot cross devices.
  const std::string& tempPath() const { return temp_path_; }
  // fsyncs the temporary file and renames it to the final path.
  Status commit();

 private:
  std::string final_path_;
  std::string temp_path_;
  bool committed_ = false;
};

// Writes `bytes` to `path` atomically.
Status writeFileAtomically(const std::string& path, std::string_view bytes);

// Checks that `dir` exists (creating it and its parents if needed) and that a file can be
// created in it; the error names the folder and the reason.
Status prepareOutputDirectory(const std::string& dir);

}  // namespace fringe::io
