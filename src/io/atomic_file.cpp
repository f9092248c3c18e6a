#include "sph/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

namespace sph {

namespace fs = std::filesystem;

fs::path temporary_path(const fs::path& path) {
  // Appended piecewise: g++ 12 warns falsely (-Wrestrict) on "." + std::string.
  std::string name(1, '.');
  name += path.filename().string();
  name += ".tmp-";
  name += std::to_string(::getpid());
  return path.parent_path() / name;
}

void sync_to_disk(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

void write_file_atomically(const fs::path& path, std::string_view bytes, std::string_view what) {
  const fs::path temporary = temporary_path(path);
  auto fail = [&](const char* step, int error) {
    std::error_code ec;
    fs::remove(temporary, ec);
    throw std::runtime_error(std::string(what) + " '" + path.string() + "': cannot " + step + " '" +
                             temporary.string() + "': " + std::strerror(error));
  };
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("create the temporary file", errno);
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int error = errno;
      ::close(fd);
      fail("write the temporary file", error);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int error = errno;
    ::close(fd);
    fail("sync the temporary file", error);
  }
  if (::close(fd) != 0) fail("close the temporary file", errno);
  std::error_code ec;
  fs::rename(temporary, path, ec);
  if (ec) {
    const int error = ec.value();
    fail("rename to the final name", error);
  }
  const fs::path folder = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  sync_to_disk(folder);  // makes the rename itself durable
}

}  // namespace sph
