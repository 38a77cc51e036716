// The driver of a fuzz harness when it is not built with libFuzzer (the gcc builds: CI's test
// suite). It runs LLVMFuzzerTestOneInput — the same function libFuzzer drives in the `fuzz`
// preset — on every file of the directories (or files) it is given, then on `--mutations N`
// mutants of each of those inputs made by a deterministic generator (`--seed S`): bit flips,
// random bytes, insertions, deletions, truncations, duplicated and spliced ranges. No coverage
// guidance, so it is a bounded black-box run, repeatable bit for bit; the coverage-guided runs
// are scripts/fuzz. A harness reports a bug by crashing (abort, a sanitizer, an exception it does
// not document): the process then dies and ctest names the test.
//
// Why hand-written: libFuzzer's own driver needs clang's -fsanitize=fuzzer at link time, which the
// gcc build cannot use; the mutation operators are the classic ones of libFuzzer's
// MutationDispatcher (facts only, no code from it).
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes read_file(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) {
    std::fprintf(stderr, "fuzz replay: cannot read '%s'\n", p.c_str());
    std::exit(2);
  }
  return Bytes(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

Bytes mutate(const Bytes& in, const std::vector<Bytes>& all, std::mt19937_64& rng) {
  Bytes b = in;
  auto pick = [&rng](std::size_t n) {
    return n == 0 ? std::size_t{0} : static_cast<std::size_t>(rng() % n);
  };
  const int rounds = 1 + static_cast<int>(rng() % 4);
  for (int r = 0; r < rounds; ++r) {
    switch (rng() % 8) {
      case 0:  // flip one bit
        if (!b.empty()) b[pick(b.size())] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
        break;
      case 1:  // one random byte
        if (!b.empty()) b[pick(b.size())] = static_cast<std::uint8_t>(rng());
        break;
      case 2: {  // an "interesting" value: 0, 0xff, 0x7f, 0x80 over 1-4 bytes
        static constexpr std::uint8_t kInteresting[] = {0x00, 0xff, 0x7f, 0x80};
        const std::size_t at = pick(b.size() + 1), n = 1 + pick(4);
        const std::uint8_t v = kInteresting[rng() % 4];
        for (std::size_t i = at; i < at + n && i < b.size(); ++i) b[i] = v;
        break;
      }
      case 3: {  // insert random bytes
        const std::size_t at = pick(b.size() + 1), n = 1 + pick(16);
        Bytes ins(n);
        for (auto& x : ins) x = static_cast<std::uint8_t>(rng());
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), ins.begin(), ins.end());
        break;
      }
      case 4: {  // erase a range
        if (b.empty()) break;
        const std::size_t at = pick(b.size()),
                          n = 1 + pick(std::min<std::size_t>(b.size() - at, 32));
        b.erase(b.begin() + static_cast<std::ptrdiff_t>(at),
                b.begin() + static_cast<std::ptrdiff_t>(at + n));
        break;
      }
      case 5:  // truncate
        b.resize(pick(b.size() + 1));
        break;
      case 6: {  // duplicate a range in place
        if (b.empty()) break;
        const std::size_t at = pick(b.size()),
                          n = 1 + pick(std::min<std::size_t>(b.size() - at, 64));
        const Bytes chunk(b.begin() + static_cast<std::ptrdiff_t>(at),
                          b.begin() + static_cast<std::ptrdiff_t>(at + n));
        const std::size_t to = pick(b.size() + 1);
        b.insert(b.begin() + static_cast<std::ptrdiff_t>(to), chunk.begin(), chunk.end());
        break;
      }
      default: {  // splice: our head, another input's tail
        const Bytes& other = all[pick(all.size())];
        const std::size_t cut = pick(b.size() + 1), from = pick(other.size() + 1);
        b.resize(cut);
        b.insert(b.end(), other.begin() + static_cast<std::ptrdiff_t>(from), other.end());
        break;
      }
    }
  }
  return b;
}

// The input being executed, written out when the harness dies so that it can be replayed and kept
// as a regression input: ./crash-<harness>-<pid> (async-signal-safe calls only).
const Bytes* g_current = nullptr;
char g_crash_path[256] = "crash";

void write_current_input() {
  if (g_current == nullptr) return;
  const int fd = ::open(g_crash_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return;
  std::size_t done = 0;
  while (done < g_current->size()) {
    const ssize_t n = ::write(fd, g_current->data() + done, g_current->size() - done);
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
  static const char msg[] = "fuzz replay: the crashing input is in ";
  (void)!::write(2, msg, sizeof msg - 1);
  (void)!::write(2, g_crash_path, std::strlen(g_crash_path));
  (void)!::write(2, "\n", 1);
}

void on_fatal_signal(int sig) {
  write_current_input();
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

}  // namespace

int main(int argc, char** argv) {
  long mutations = 0;
  std::uint64_t seed = 1;
  std::vector<std::filesystem::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--mutations" && i + 1 < argc) {
      mutations = std::strtol(argv[++i], nullptr, 10);
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "usage: %s [--mutations N] [--seed S] DIR|FILE...\n", argv[0]);
      return 2;
    } else {
      inputs.emplace_back(a);
    }
  }
  std::vector<std::filesystem::path> files;
  for (const auto& in : inputs) {
    if (std::filesystem::is_directory(in)) {
      for (const auto& e : std::filesystem::directory_iterator(in))
        if (e.is_regular_file()) files.push_back(e.path());
    } else if (std::filesystem::is_regular_file(in)) {
      files.push_back(in);
    } else {
      std::fprintf(stderr, "fuzz replay: '%s' is neither a file nor a directory\n", in.c_str());
      return 2;
    }
  }
  std::sort(files.begin(), files.end());  // deterministic order
  std::vector<Bytes> corpus;
  for (const auto& f : files) corpus.push_back(read_file(f));
  if (corpus.empty()) corpus.emplace_back();  // at least the empty input
  const std::string self = std::filesystem::path(argv[0]).filename().string();
  std::snprintf(g_crash_path, sizeof g_crash_path, "crash-%s-%d", self.c_str(),
                static_cast<int>(::getpid()));
  for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) std::signal(sig, on_fatal_signal);
  std::size_t executed = 0;
  for (const Bytes& b : corpus) {
    g_current = &b;
    LLVMFuzzerTestOneInput(b.data(), b.size());
    ++executed;
  }
  std::mt19937_64 rng(seed);
  for (const Bytes& b : corpus) {
    for (long m = 0; m < mutations; ++m) {
      const Bytes x = mutate(b, corpus, rng);
      g_current = &x;
      LLVMFuzzerTestOneInput(x.data(), x.size());
      ++executed;
    }
  }
  g_current = nullptr;
  std::printf("fuzz replay: %zu inputs from %zu files, %zu executions (seed %llu), no crash\n",
              corpus.size(), files.size(), executed, static_cast<unsigned long long>(seed));
  return 0;
}
