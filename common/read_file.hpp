#pragma once
// The whole of an input file, for configurations, manifests and meshes. A path that is missing,
// a directory or another non-regular file (a device, a pipe), or unreadable, is an error that
// names the path and says which: an std::ifstream opens a directory and reads nothing from it,
// which once made a directory given as a configuration run on the defaults.

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "common/result.hpp"

namespace semexp {

inline Result<std::string> read_file(const std::string& path) {
  // O_NONBLOCK: a FIFO without a writer does not block the open (it is refused below).
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) {
    const int e = errno;
    return Status(e == ENOENT ? ErrorCode::kNotFound : ErrorCode::kIo,
                  path + (e == ENOENT ? ": no such file"
                                      : ": cannot open: " + std::string(std::strerror(e))));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    const bool dir = S_ISDIR(st.st_mode);
    ::close(fd);
    return Status(ErrorCode::kBadInput, path + (dir ? ": is a directory" : ": not a regular file"));
  }
  std::string out;
  out.resize(static_cast<size_t>(st.st_size));
  size_t got = 0;
  while (got < out.size()) {
    const ssize_t n = ::read(fd, out.data() + got, out.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = n < 0 ? errno : 0;
      ::close(fd);
      return Status(
          ErrorCode::kIo,
          path + ": read failed" + (e ? ": " + std::string(std::strerror(e)) : " (file shrank)"));
    }
    got += static_cast<size_t>(n);
  }
  ::close(fd);
  return out;
}

}  // namespace semexp
