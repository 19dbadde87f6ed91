// Replays a fuzz target's corpus without libFuzzer (for ctest in every build, sanitized or
// not): each argument is a file or a directory of files, each file one input.
//
// With `--mutate SECONDS` it also fuzzes without libFuzzer (for builds without clang): for
// that long it takes a random corpus input, applies a few random edits (byte flips, inserted,
// deleted or repeated ranges, splices with another input, tokens the readers care about such
// as "nan", "1e308", "-1", a byte-order mark or separators) and runs the target. A crash, an
// escaped exception or an input running longer than 10 s writes the input to
// `crash-<pid>` / `timeout-<pid>` in the working directory and exits non-zero.
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstddef>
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

// The input being run, for the signal handlers (written with write(2) only).
const std::string* g_current = nullptr;

void Dump(const char* prefix) {
  if (g_current == nullptr) return;
  char name[64];
  std::snprintf(name, sizeof name, "%s-%d", prefix, static_cast<int>(getpid()));
  const int fd = open(name, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) {
    const ssize_t n = write(fd, g_current->data(), g_current->size());
    (void)n;
    close(fd);
  }
  const char msg[] = "fuzz: input written to ";
  ssize_t n = write(2, msg, sizeof msg - 1);
  n = write(2, name, std::strlen(name));
  n = write(2, "\n", 1);
  (void)n;
}

extern "C" void OnCrash(int sig) {
  Dump("crash");
  signal(sig, SIG_DFL);
  raise(sig);
}
extern "C" void OnTimeout(int) {
  Dump("timeout");
  _exit(3);
}
void OnTerminate() {
  Dump("crash");
  std::abort();
}

std::vector<std::string> LoadInputs(int argc, char** argv, int first) {
  std::vector<std::string> inputs;
  for (int i = first; i < argc; ++i) {
    std::vector<std::filesystem::path> files;
    if (std::filesystem::is_directory(argv[i])) {
      for (const auto& e : std::filesystem::directory_iterator(argv[i]))
        if (e.is_regular_file()) files.push_back(e.path());
    } else {
      files.emplace_back(argv[i]);
    }
    for (const auto& f : files) {
      std::ifstream in(f, std::ios::binary);
      inputs.emplace_back((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    }
  }
  return inputs;
}

void Run(const std::string& input) {
  g_current = &input;
  LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(input.data()), input.size());
  g_current = nullptr;
}

std::string Mutate(const std::vector<std::string>& corpus, std::mt19937_64& rng) {
  static const char* const kTokens[] = {"nan", "inf", "-inf", "1e308", "1e-308", "-1", "0", "9007199254740993",
                                        "18446744073709551616", "\xEF\xBB\xBF", ",", ";", "\t", "\n", "\r\n", "\"",
                                        "=", "[", "]", "#", "e", ".", "_mm", "_um", "\"\"", "[pellet]", "[tpa]"};
  auto pick = [&](std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(rng() % n); };
  std::string s = corpus[pick(corpus.size())];
  const int edits = 1 + static_cast<int>(rng() % 8);
  for (int e = 0; e < edits; ++e) {
    const std::size_t at = pick(s.size() + 1);
    switch (rng() % 7) {
      case 0:
        if (!s.empty()) s[pick(s.size())] ^= static_cast<char>(1u << (rng() % 8));
        break;
      case 1: s.insert(at, 1, static_cast<char>(rng() % 256)); break;
      case 2: s.erase(at, pick(16) + 1); break;
      case 3: {
        const std::size_t from = pick(s.size() + 1);
        s.insert(at, s.substr(from, pick(32) + 1));
        break;
      }
      case 4: {
        const std::string& other = corpus[pick(corpus.size())];
        const std::size_t from = pick(other.size() + 1);
        s = s.substr(0, at) + other.substr(from, pick(256) + 1);
        break;
      }
      default: s.insert(at, kTokens[pick(sizeof kTokens / sizeof kTokens[0])]); break;
    }
  }
  if (s.size() > 65536) s.resize(65536);
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  double mutate_seconds = 0.0;
  int first = 1;
  if (argc > 2 && std::string(argv[1]) == "--mutate") {
    mutate_seconds = std::atof(argv[2]);
    first = 3;
  }
  signal(SIGSEGV, OnCrash);
  signal(SIGBUS, OnCrash);
  signal(SIGFPE, OnCrash);
  signal(SIGILL, OnCrash);
  signal(SIGABRT, OnCrash);
  signal(SIGALRM, OnTimeout);
  std::set_terminate(OnTerminate);

  const std::vector<std::string> corpus = LoadInputs(argc, argv, first);
  for (const std::string& input : corpus) {
    alarm(10);
    Run(input);
  }
  alarm(0);
  std::printf("replayed %zu inputs\n", corpus.size());
  if (corpus.empty()) return 1;
  if (mutate_seconds <= 0.0) return 0;

  std::mt19937_64 rng(static_cast<std::uint64_t>(getpid()));
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(mutate_seconds);
  long runs = 0;
  while (std::chrono::steady_clock::now() < end) {
    const std::string input = Mutate(corpus, rng);
    alarm(10);
    Run(input);
    ++runs;
  }
  alarm(0);
  std::printf("mutated %ld inputs in %.0f s: no crash, no hang\n", runs, mutate_seconds);
  return 0;
}
