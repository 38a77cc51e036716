// BagReader: the open file.
#include "reader_impl.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace encircle::bag::detail {

BagFile::BagFile(std::filesystem::path path) : path_(std::move(path)) {
  fd_ = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw BagError("bag " + path_.string() + ": cannot open: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0) {
    const int err = errno;
    ::close(fd_);
    throw BagError("bag " + path_.string() + ": cannot stat: " + std::strerror(err));
  }
  size_ = static_cast<std::uint64_t>(st.st_size);
}

BagFile::~BagFile() {
  if (fd_ >= 0) ::close(fd_);
}

std::string BagFile::where(std::uint64_t off) const {
  return path_.string() + " at byte " + std::to_string(off);
}

std::vector<std::uint8_t> BagFile::read_at(std::uint64_t off, std::uint64_t n) const {
  if (off > size_ || n > size_ - off) {
    throw BagError("bag " + where(off) + ": read of " + std::to_string(n) +
                       " bytes beyond the end of the file",
                   off);
  }
  std::vector<std::uint8_t> out(static_cast<std::size_t>(n));
  std::size_t done = 0;
  while (done < n) {
    const ssize_t r =
        ::pread(fd_, out.data() + done, out.size() - done, static_cast<off_t>(off + done));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) {
      throw BagError("bag " + where(off + done) + ": read failed: " +
                         (r == 0 ? "unexpected end of file" : std::strerror(errno)),
                     off + done);
    }
    done += static_cast<std::size_t>(r);
  }
  return out;
}

}  // namespace encircle::bag::detail
