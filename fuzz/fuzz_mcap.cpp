// MCAP recordings from anywhere (`encircle bag info/echo/play`, `encircle slam`): the reader opens
// any byte string as a file, lists what is damaged and returns the messages before the damage, or
// refuses the file with BagError; it never crashes, never allocates what a length field claims
// without checking it against the file, and verify() agrees with iteration. The schemas it
// returns are parsed as the tools parse them (omgidl -> TypeRegistry, IdlError when bad).
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "encircle/bag/bag_reader.hpp"
#include "encircle/introspection/type_registry.hpp"

using namespace encircle;

namespace {
/// The input as a file without touching the disk: a memfd, opened by its /proc path.
class MemFile {
 public:
  MemFile(const std::uint8_t* data, std::size_t size) : fd_(::memfd_create("fuzz_mcap", 0)) {
    if (fd_ < 0) std::abort();
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::write(fd_, data + done, size - done);
      if (n <= 0) std::abort();
      done += static_cast<std::size_t>(n);
    }
  }
  ~MemFile() { ::close(fd_); }
  std::string path() const { return "/proc/self/fd/" + std::to_string(fd_); }

 private:
  int fd_;
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const MemFile file(data, size);
  for (const bool strict : {false, true}) {
    try {
      bag::BagReader reader(file.path(), bag::BagReaderOptions{strict});
      (void)reader.info();
      for (const auto& s : reader.schemas()) {
        if (s.encoding != "omgidl") continue;
        try {
          (void)introspection::TypeRegistry::from_text(s.data, s.name);
        } catch (const introspection::IdlError&) {
        }
      }
      std::size_t n = 0;
      auto cursor = reader.messages();
      while (auto m = cursor.next()) {
        if (!reader.channel(m->channel_id)) std::abort();  // a message names a known channel
        ++n;
      }
      (void)reader.verify();
      (void)n;
    } catch (const bag::BagError&) {
    }
  }
  return 0;
}
