// Writing a file so that a crash, kill -9 or full disk never leaves a
// half-written file under its name: the bytes go to ".NAME.tmp-PID" in the
// same folder, are synced, and the temporary is renamed over NAME. On any
// failure the temporary is removed and the error names the file and the
// system's reason ("No space left on device").
#pragma once

#include <filesystem>
#include <string_view>

namespace sph {

// The temporary name write_file_atomically uses for `path` in this process.
std::filesystem::path temporary_path(const std::filesystem::path& path);

// Throws std::runtime_error "cannot write PATH: REASON". `what` names the
// kind of file in the message ("snapshot", "scene file").
void write_file_atomically(const std::filesystem::path& path, std::string_view bytes,
                           std::string_view what = "file");

// fsync of a file or folder; errors are ignored (best effort, as for a
// folder on a file system that cannot sync it).
void sync_to_disk(const std::filesystem::path& path);

}  // namespace sph
