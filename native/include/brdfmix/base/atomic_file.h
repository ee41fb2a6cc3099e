#pragma once
// Every file brdfmix writes goes through here: the bytes go to a temporary file beside the target
// (a unique name: ".NAME.tmp-<pid>-<time>-<counter>", so concurrent writers never share one),
// which is renamed over it only when complete, so a failure never leaves a half-written file and
// never damages an existing one; the temporary is removed on every failure. The file is created
// with the ordinary 0666 mode, so its permissions follow the umask like any other file.
#include <functional>
#include <ostream>
#include <string>
#include <vector>

namespace brdfmix {

/// Calls write(stream) on a temporary file next to `path`, then renames it to `path`.
/// Throws IoError naming `path` (the temporary is removed) if anything fails, and InvalidArgument
/// before writing anything when `path` is the same file as one of `inputs` (the caller's inputs
/// that must not be replaced by their own output).
void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write,
                           const std::vector<std::string>& inputs = {});

/// For writers that need a path rather than a stream (OpenImageIO): write_to(tmp) must create the
/// temporary file `tmp` (beside `path`, ending in `extension` so a library that picks the format
/// by extension sees the right one) or throw; it is then renamed to `path`. The temporary is removed
/// on any failure. Same `inputs` check as write_file_atomically.
void write_path_atomically(const std::string& path, const std::string& extension,
                           const std::function<void(const std::string& tmp)>& write_to,
                           const std::vector<std::string>& inputs = {});

/// Throws InvalidArgument when `output` names the same file as one of `inputs` (same path after
/// normalisation, or, when both exist, the same file through links).
void refuse_output_equal_to_input(const std::string& output, const std::vector<std::string>& inputs);

}  // namespace brdfmix
