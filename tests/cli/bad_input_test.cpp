// The bad-input corpus (tests/data/bad/<command>/<case>.case, format in tests/data/bad/README.md):
// every case runs the program once in a fresh directory and checks the exit code, that a
// failure is exactly one line on stderr matching the case's pattern with nothing on stdout,
// that no file appeared or changed (inputs keep their checksums, no partial outputs) and that
// nothing hangs (a case is killed after 60 s and fails).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "run_program.h"

namespace pelletcal::testing {
namespace {

namespace fs = std::filesystem;

struct BadCase {
  std::string name;  // command_case
  std::string path;
  std::vector<std::string> args;  // "@name": file of the case directory, "%data%": tests/data
  int exit_code = 2;
  std::string error;   // regex the one stderr line must match (failures)
  std::string output;  // regex stdout must match (exit 0)
  std::string stdin_file;
  bool creates = false;  // a successful case may write the files it names
  std::vector<std::pair<std::string, std::string>> files;  // name -> contents ("x/" is a directory)
  std::map<std::string, std::string> copies;  // name -> file under tests/data to copy there (binary files)
};

std::vector<std::string> SplitArgs(const std::string& text) {
  std::vector<std::string> args;
  std::string current;
  bool quoted = false, any = false;
  for (char c : text) {
    if (c == '\'') {
      quoted = !quoted;
      any = true;
    } else if (!quoted && (c == ' ' || c == '\t')) {
      if (any || !current.empty()) args.push_back(current);
      current.clear();
      any = false;
    } else {
      current += c;
    }
  }
  if (any || !current.empty()) args.push_back(current);
  return args;
}

BadCase ParseCase(const fs::path& path) {
  BadCase c;
  c.path = path.string();
  c.name = path.parent_path().filename().string() + "_" + path.stem().string();
  std::replace(c.name.begin(), c.name.end(), '-', '_');
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::string* file = nullptr;
  while (std::getline(in, line)) {
    if (line.rfind("=== ", 0) == 0) {
      c.files.emplace_back(line.substr(4), "");
      file = &c.files.back().second;
      continue;
    }
    if (file != nullptr) {
      *file += line + "\n";
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = line.substr(0, colon);
    std::string value = line.substr(colon + 1);
    value.erase(0, value.find_first_not_of(' '));
    if (key == "args") c.args = SplitArgs(value);
    else if (key == "exit") c.exit_code = std::stoi(value);
    else if (key == "error") c.error = value;
    else if (key == "output") c.output = value;
    else if (key == "stdin") c.stdin_file = value;
    else if (key == "creates") c.creates = value == "yes";
  }
  // "=== name (no newline)" keeps a file without a final newline; "=== name (empty)" is empty;
  // "=== name (copy %data%/x)" is a copy of a file under tests/data (binary files: HDF5),
  // "=== name (copy %src%/x)" of a file of the source tree.
  for (auto& [name, contents] : c.files) {
    const auto copy = name.find(" (copy %");
    if (copy != std::string::npos && name.back() == ')') {
      std::string source = name.substr(copy + 7, name.size() - copy - 8);
      for (const auto& [tag, root] : {std::pair<std::string, std::string>{"%data%", PELLETCAL_TEST_DATA_DIR},
                                      {"%src%", PELLETCAL_SOURCE_DIR}})
        if (source.rfind(tag, 0) == 0) source = root + source.substr(tag.size());
      name.erase(copy);
      c.copies[name] = source;
      continue;
    }
    for (const std::string tag : {" (no newline)", " (empty)"}) {
      if (name.size() > tag.size() && name.compare(name.size() - tag.size(), tag.size(), tag) == 0) {
        name.erase(name.size() - tag.size());
        if (tag == " (empty)") contents.clear();
        else if (!contents.empty()) contents.pop_back();
      }
    }
  }
  return c;
}

std::vector<BadCase> AllCases() {
  std::vector<BadCase> cases;
  const fs::path root = fs::path(PELLETCAL_TEST_DATA_DIR) / "bad";
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(root, ec))
    if (e.path().extension() == ".case") cases.push_back(ParseCase(e.path()));
  std::sort(cases.begin(), cases.end(), [](const BadCase& a, const BadCase& b) { return a.name < b.name; });
  return cases;
}

// Every regular file under `dir` with its contents.
std::map<std::string, std::string> Snapshot(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = ReadFile(e.path().string());
    else if (e.is_directory()) files[fs::relative(e.path(), dir).string() + "/"] = "";
  return files;
}

std::string Drain(int fd) {
  std::string data;
  char buffer[65536];
  for (;;) {
    const ssize_t n = read(fd, buffer, sizeof buffer);
    if (n <= 0) break;
    data.append(buffer, static_cast<std::size_t>(n));
  }
  close(fd);
  return data;
}

// Runs the program in `cwd` with stdin from `stdin_path` (or /dev/null); kills it after
// `timeout` and reports exit code -1 then.
ProgramOutput RunWithTimeout(const std::vector<std::string>& args, const std::string& cwd,
                             const std::string& stdin_path, std::chrono::seconds timeout) {
  int out_pipe[2], err_pipe[2];
  if (pipe(out_pipe) != 0 || pipe(err_pipe) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(out_pipe[1], 1);
    dup2(err_pipe[1], 2);
    close(out_pipe[0]);
    close(err_pipe[0]);
    const int in = open(stdin_path.empty() ? "/dev/null" : stdin_path.c_str(), O_RDONLY);
    dup2(in, 0);
    if (chdir(cwd.c_str()) != 0) _exit(127);
    std::string program = PELLETCAL_BINARY;
    std::vector<std::string> copy = args;
    std::vector<char*> argv{program.data()};
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(program.c_str(), argv.data());
    _exit(127);
  }
  close(out_pipe[1]);
  close(err_pipe[1]);
  ProgramOutput r;
  std::thread out_reader([&] { r.out = Drain(out_pipe[0]); });
  std::thread err_reader([&] { r.err = Drain(err_pipe[0]); });
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  bool killed = false;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      killed = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  out_reader.join();
  err_reader.join();
  r.exit_code = killed ? -1 : WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, OneLineErrorNoFileChanged) {
  const BadCase& c = GetParam();
  ASSERT_FALSE(c.args.empty()) << c.path << ": no args";
  TempDir dir;
  for (const auto& [name, contents] : c.files) {
    if (!name.empty() && name.back() == '/') fs::create_directories(dir.File(name));
    else if (c.copies.count(name)) {
      ASSERT_TRUE(fs::is_regular_file(c.copies.at(name))) << c.path << ": no file " << c.copies.at(name);
      fs::copy_file(c.copies.at(name), dir.File(name));
    } else dir.Write(name, contents);
  }
  std::vector<std::string> args;
  std::vector<std::string> data_inputs;  // repository files the case reads: must stay unchanged
  for (std::string a : c.args) {
    for (std::size_t p; (p = a.find("%data%")) != std::string::npos;) a.replace(p, 6, PELLETCAL_TEST_DATA_DIR);
    for (std::size_t p; (p = a.find("%src%")) != std::string::npos;) a.replace(p, 5, PELLETCAL_SOURCE_DIR);
    if (!a.empty() && a[0] == '@') a = dir.File(a.substr(1));
    const auto eq = a.find('=');
    if (a.find(PELLETCAL_SOURCE_DIR) == 0 && fs::is_regular_file(a)) data_inputs.push_back(a);
    else if (eq != std::string::npos && fs::is_regular_file(a.substr(eq + 1))) data_inputs.push_back(a.substr(eq + 1));
    args.push_back(a);
  }
  std::map<std::string, std::string> data_before;
  for (const auto& f : data_inputs) data_before[f] = ReadFile(f);
  const auto before = Snapshot(dir.path());
  const std::string stdin_path = c.stdin_file.empty() ? "" : dir.File(c.stdin_file.substr(c.stdin_file[0] == '@'));

  const ProgramOutput r = RunWithTimeout(args, dir.path(), stdin_path, std::chrono::seconds(60));
  ASSERT_NE(r.exit_code, -1) << c.path << ": still running after 60 s (killed)";
  EXPECT_EQ(r.exit_code, c.exit_code) << c.path << "\nstderr: " << r.err;
  if (c.exit_code != 0) {
    EXPECT_EQ(CountLines(r.err), 1) << c.path << ": " << r.err;
    const std::string prefix = c.exit_code == 130 ? "pelletcal: " : "pelletcal: error: ";
    EXPECT_EQ(r.err.rfind(prefix, 0), 0u) << c.path << ": " << r.err;
    EXPECT_TRUE(std::regex_search(r.err, std::regex(c.error))) << c.path << ": expected /" << c.error << "/ in\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << c.path << ": " << r.out;
  } else if (!c.output.empty()) {
    EXPECT_TRUE(std::regex_search(r.out, std::regex(c.output))) << c.path << ": expected /" << c.output << "/ in\n" << r.out;
  }
  const auto after = Snapshot(dir.path());
  if (!c.creates) {
    EXPECT_EQ(after.size(), before.size()) << c.path << ": files appeared or vanished";
  }
  for (const auto& [name, contents] : before) {
    const auto it = after.find(name);
    ASSERT_NE(it, after.end()) << c.path << ": " << name << " was removed";
    if (!c.creates) {
      EXPECT_TRUE(it->second == contents) << c.path << ": " << name << " was changed";
    }
  }
  for (const auto& [f, contents] : data_before) EXPECT_TRUE(ReadFile(f) == contents) << f << " was changed";
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadInput, ::testing::ValuesIn(AllCases()),
                         [](const ::testing::TestParamInfo<BadCase>& case_info) { return case_info.param.name; });

// The corpus covers every command and the formats they read; a new command ships with its cases.
TEST(BadInputCorpus, CoversEveryCommand) {
  std::map<std::string, int> per_command;
  for (const BadCase& c : AllCases()) per_command[c.args.empty() ? "" : c.args[0]]++;
  for (const char* command : {"doe", "anova", "optimize", "simulate", "tpa", "calibrate"})
    EXPECT_GE(per_command[command], 2) << command << " has fewer than 2 bad-input cases";
}

}  // namespace
}  // namespace pelletcal::testing
