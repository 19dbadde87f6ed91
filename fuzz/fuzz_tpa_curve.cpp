// Fuzz target: the texture-analyser curve reader, through the `tpa` command as a user runs it
// (in process, output discarded). Every input must end with exit code 0 (analysed) or 2 (bad
// input, one line); exit 1 means an internal exception escaped as a message, a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "common.h"
#include "fuzz_support.h"

using namespace pelletcal;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::WriteScratch(data, size, ".csv");
  CLI::App app{"pelletcal"};
  app.require_subcommand(1);
  cli::AddTpaCommand(app);
  std::vector<std::string> args{"pelletcal", "tpa", path, "--format", "json"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  std::ostringstream out, err;
  std::streambuf* old_out = std::cout.rdbuf(out.rdbuf());
  std::streambuf* old_err = std::cerr.rdbuf(err.rdbuf());
  const int code = cli::RunApp(app, static_cast<int>(argv.size()), argv.data());
  std::cout.rdbuf(old_out);
  std::cerr.rdbuf(old_err);
  if (code != 0 && code != 2) {
    std::fprintf(stderr, "tpa exit %d: %s\n", code, err.str().c_str());
    __builtin_trap();
  }
  return 0;
}
