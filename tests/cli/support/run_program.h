// Runs the pelletcal program in a child process and captures what a user would see.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace pelletcal::testing {

struct ProgramOutput {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// Runs build/bin/pelletcal with `args` (no shell: arguments are passed verbatim) and an
// optional working directory; stdin is /dev/null.
ProgramOutput RunPelletcal(const std::vector<std::string>& args, const std::string& cwd = "");
// Starts build/bin/pelletcal with `args` in the background (output discarded) and returns its
// process id, for tests that interrupt or kill it.
pid_t StartPelletcal(const std::vector<std::string>& args);

// A fresh empty directory under the system temp dir, removed by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }
  void Write(const std::string& name, const std::string& contents) const;
  std::vector<std::string> List() const;  // file names in the directory

 private:
  std::string path_;
};

std::string ReadFile(const std::string& path);
int CountLines(const std::string& text);
// A failed command as a user should see it: non-zero exit, exactly one line on stderr that
// contains `must_contain`, nothing on stdout.
void ExpectOneLineError(const ProgramOutput& r, const std::string& must_contain);
std::string DataPath(const std::string& relative);  // under tests/data
std::string SourcePath(const std::string& relative);  // under the source tree

}  // namespace pelletcal::testing
