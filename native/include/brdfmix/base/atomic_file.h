#pragma once
// Every file brdfmix writes goes through here: the bytes go to a temporary file beside the target,
// which is renamed over it only when complete, so a failure never leaves a half-written file and
// never damages an existing one.
#include <functional>
#include <ostream>
#include <string>

namespace brdfmix {

/// Calls write(stream) on a temporary file next to `path`, then renames it to `path`.
/// Throws IoError naming `path` (the temporary is removed) if anything fails.
void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write);

/// A temporary path in the same folder as `path` (same file system, so rename is atomic).
std::string temporary_path_beside(const std::string& path);

/// Renames tmp to path (replacing it); removes tmp and throws IoError on failure.
void commit_temporary(const std::string& tmp, const std::string& path);

}  // namespace brdfmix
