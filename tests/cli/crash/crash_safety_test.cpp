// Crash safety of `pelletcal calibrate` (ctest label `crash`): a campaign killed with SIGKILL
// at random (seeded) moments, during an archive rebuild and during the final report, resumed
// each time, loses no finished run and ends with the table of an uninterrupted campaign; the
// same under `mpirun -np 2` (every process of the job killed at once, as by a power cut); and
// Ctrl-C under mpirun ends with 130 with the journal intact.
//
// The moments "during an archive rebuild" and "during the final report" are reached
// exactly with the program's test hook PELLETCAL_TEST_STOP_AT (cli/common.h): the program stops
// itself (SIGSTOP) there, the test checks that the temporary file is half written and kills the
// whole process tree with SIGKILL.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "run_program.h"

namespace pelletcal::testing {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

const std::string kMeasured = DataPath("calibrate/measured.csv");

// The test campaign cut to one round (26 runs: 23 design, 3 verification, maybe 3 fresh).
std::string OneRoundConfig(const TempDir& dir) {
  std::string text = ReadFile(DataPath("calibrate/campaign.toml"));
  text = std::regex_replace(text, std::regex("max_rounds = 3"), "max_rounds = 1");
  dir.Write("c.toml", text);
  return dir.File("c.toml");
}

bool MpirunWorks() {
  static const bool works =
      std::system("command -v mpirun > /dev/null 2>&1 && mpirun --allow-run-as-root --oversubscribe -np 2 true "
                  "> /dev/null 2>&1") == 0;
  return works;
}

std::vector<std::string> MpiPrefix() { return {"mpirun", "--allow-run-as-root", "--oversubscribe", "-np", "2"}; }

// argv for a campaign in `dir` (threads: --jobs 2; mpi: under mpirun -np 2).
std::vector<std::string> CampaignArgv(const std::string& config, const TempDir& dir, bool mpi) {
  std::vector<std::string> argv = mpi ? MpiPrefix() : std::vector<std::string>{};
  argv.insert(argv.end(), {PELLETCAL_BINARY, "calibrate", "--config", config, "--measurements", kMeasured, "--archive",
                           dir.File("campaign.h5"), "--format", "json", "-o", dir.File("out.json")});
  if (!mpi) argv.insert(argv.end(), {"--jobs", "2"});
  return argv;
}

// Starts `argv` (argv[0] looked up in PATH) in its own process group with `env` added;
// stdout and stderr go to `log`.
pid_t Start(const std::vector<std::string>& argv, const std::vector<std::string>& env, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    setpgid(0, 0);
    for (const std::string& e : env) putenv(const_cast<char*>(e.c_str()));
    if (!freopen(log.c_str(), "w", stdout) || !freopen("/dev/null", "r", stdin)) _exit(127);
    dup2(fileno(stdout), 2);
    std::vector<std::string> copy = argv;
    std::vector<char*> args;
    for (auto& a : copy) args.push_back(a.data());
    args.push_back(nullptr);
    execvp(args[0], args.data());
    _exit(127);
  }
  return pid;
}

struct ProcInfo {
  pid_t pid = 0, ppid = 0;
  char state = '?';
};

std::vector<ProcInfo> AllProcesses() {
  std::vector<ProcInfo> list;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc", ec)) {
    const std::string name = e.path().filename().string();
    if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit)) continue;
    std::string stat;
    try {  // a process that ends meanwhile makes the read fail (ESRCH), which libstdc++ throws
      std::ifstream in(e.path() / "stat");
      stat.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    } catch (const std::exception&) {
      continue;
    }
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 2));
    ProcInfo p;
    p.pid = static_cast<pid_t>(std::stol(name));
    rest >> p.state >> p.ppid;
    list.push_back(p);
  }
  return list;
}

// `root` and all its descendants that still exist (zombies excluded).
std::vector<ProcInfo> Tree(pid_t root) {
  const std::vector<ProcInfo> all = AllProcesses();
  std::set<pid_t> members{root};
  for (bool grew = true; grew;) {
    grew = false;
    for (const ProcInfo& p : all)
      if (!members.count(p.pid) && members.count(p.ppid)) grew = members.insert(p.pid).second || grew;
  }
  std::vector<ProcInfo> tree;
  for (const ProcInfo& p : all)
    if (members.count(p.pid) && p.state != 'Z' && p.state != 'X') tree.push_back(p);
  return tree;
}

// SIGKILL to `root` and every descendant at once (a power cut); waits until all are gone.
void KillTree(pid_t root) {
  const std::vector<ProcInfo> tree = Tree(root);
  for (const ProcInfo& p : tree) kill(p.pid, SIGKILL);
  int status = 0;
  waitpid(root, &status, 0);
  const auto deadline = Clock::now() + std::chrono::seconds(20);
  for (;;) {
    bool alive = false;
    for (const ProcInfo& p : AllProcesses())
      for (const ProcInfo& t : tree) alive |= p.pid == t.pid && p.state != 'Z' && p.state != 'X';
    if (!alive || Clock::now() > deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

// Waits until a process of the tree has stopped itself (the test hook); false if `root`
// exited or `timeout` passed first.
bool WaitForStop(pid_t root, std::chrono::seconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    for (const ProcInfo& p : Tree(root))
      if (p.state == 'T') return true;
    int status = 0;
    if (waitpid(root, &status, WNOHANG) == root) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

// Finished run files of the journal.
std::set<std::string> RunFiles(const TempDir& dir) {
  std::set<std::string> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir.File("campaign.h5.runs"), ec))
    if (e.path().extension() == ".h5" && e.path().filename().string()[0] != '.') files.insert(e.path().filename());
  return files;
}

// Temporary files (".name.tmp-PID-N") in the directory and the journal.
std::vector<std::string> Temporaries(const TempDir& dir) {
  std::vector<std::string> found;
  for (const std::string& d : {dir.path(), dir.File("campaign.h5.runs")}) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(d, ec))
      if (e.path().filename().string().find(".tmp-") != std::string::npos) found.push_back(e.path().filename());
  }
  return found;
}

bool HasTemporary(const TempDir& dir, const std::string& of) {
  for (const std::string& t : Temporaries(dir))
    if (t.rfind("." + of + ".tmp-", 0) == 0) return true;
  return false;
}

// A campaign archive HDF5 opens, with the attributes written first and last.
bool IsCompleteArchive(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) return false;
  const bool ok = H5Aexists(file, "campaign_toml") > 0 && H5Aexists(file, "decisions_json") > 0 &&
                  H5Lexists(file, "runs", H5P_DEFAULT) > 0;
  H5Fclose(file);
  return ok;
}

json Comparable(json j) {
  for (const char* key : {"wall_s", "runs_simulated", "runs_resumed", "archive"}) j.erase(key);
  j["input"].erase("jobs");
  for (auto& m : j["results"]) m.erase("wall_s");
  return j;
}

struct KillFigures {
  int kills = 0, random_kills = 0, during_archive = 0, during_report = 0, finished_early = 0;
  int runs_total = 0;
  double wall_s = 0;
};

// The kill plan: `random` random moments (seeded), an archive rebuild after the third and
// after the sixth, the final report last.
std::vector<std::string> KillPlan(int random) {
  std::vector<std::string> plan(static_cast<std::size_t>(random), "random");
  plan.insert(plan.begin() + std::min(3, random), "archive:1");
  plan.insert(plan.begin() + std::min(7, random + 1), "archive:2");
  plan.push_back("output:1");
  return plan;
}

// Runs the campaign of `config` in `dir` through `plan`, killing it each time, then once to
// the end; checks that no finished run is ever lost and returns the final output.
json KillAndResume(const std::string& config, const TempDir& dir, bool mpi, const std::vector<std::string>& plan,
                   double reference_s, std::uint32_t seed, KillFigures* figures) {
  std::mt19937 random(seed);
  // A random moment after the start: up to 8 % of an uninterrupted campaign, so the nine or so
  // random kills land all over the campaign (starts, runs being written, between rounds)
  // before the last kills finish it.
  std::uniform_real_distribution<double> moment(0.02, 0.08);
  const auto start = Clock::now();
  std::set<std::string> before = RunFiles(dir);
  for (std::size_t k = 0; k < plan.size(); ++k) {
    const std::string& what = plan[k];
    std::vector<std::string> env;
    if (what != "random") env.push_back("PELLETCAL_TEST_STOP_AT=" + what);
    const std::string archive_before = fs::exists(dir.File("campaign.h5")) ? ReadFile(dir.File("campaign.h5")) : "";
    // A random kill may land after a run had already written its report (while it exits).
    const std::string report_before = fs::exists(dir.File("out.json")) ? ReadFile(dir.File("out.json")) : "";
    const pid_t pid = Start(CampaignArgv(config, dir, mpi), env, dir.File("log.txt"));
    if (what == "random") {
      const auto at = std::chrono::duration<double>(moment(random) * reference_s);
      std::this_thread::sleep_for(at);
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) {
        ++figures->finished_early;  // done before the moment came: not a kill
        continue;
      }
      KillTree(pid);
      ++figures->random_kills;
    } else {
      const bool stopped = WaitForStop(pid, std::chrono::seconds(300));
      EXPECT_TRUE(stopped) << what << ": the program never reached the point\n" << ReadFile(dir.File("log.txt"));
      if (!stopped) {
        KillTree(pid);
        continue;
      }
      if (what.rfind("archive", 0) == 0) {
        // Half a rebuild: the temporary archive is there, the archive is still the last complete
        // one (of this invocation's earlier rebuild or of the previous invocation).
        EXPECT_TRUE(HasTemporary(dir, "campaign.h5")) << "no temporary archive while stopped in a rebuild";
        const std::string at_stop = fs::exists(dir.File("campaign.h5")) ? ReadFile(dir.File("campaign.h5")) : "";
        if (what == "archive:1") {
          EXPECT_EQ(at_stop, archive_before) << "the first rebuild touched the archive early";
        }
        KillTree(pid);
        EXPECT_EQ(fs::exists(dir.File("campaign.h5")) ? ReadFile(dir.File("campaign.h5")) : "", at_stop)
            << "the kill during the rebuild changed the archive";
        if (!at_stop.empty()) {
          EXPECT_TRUE(IsCompleteArchive(dir.File("campaign.h5")));
        }
        ++figures->during_archive;
      } else {
        EXPECT_TRUE(HasTemporary(dir, "out.json")) << "no temporary report while stopped in the report";
        KillTree(pid);
        EXPECT_EQ(fs::exists(dir.File("out.json")) ? ReadFile(dir.File("out.json")) : "", report_before)
            << "the report changed although its writer was killed before the rename";
        ++figures->during_report;
      }
    }
    ++figures->kills;
    // Nothing finished is ever lost.
    const std::set<std::string> after = RunFiles(dir);
    for (const std::string& f : before) EXPECT_TRUE(after.count(f)) << "kill " << k << " (" << what << ") lost " << f;
    before = after;
  }
  // The last run: every finished run is read back (a damaged run file would be simulated
  // again and counted in runs_simulated).
  const std::vector<std::string> argv = CampaignArgv(config, dir, mpi);
  const pid_t pid = Start(argv, {}, dir.File("log.txt"));
  int status = 0;
  waitpid(pid, &status, 0);
  figures->wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  EXPECT_TRUE(WIFEXITED(status) && (WEXITSTATUS(status) == 0 || WEXITSTATUS(status) == 4))
      << ReadFile(dir.File("log.txt"));
  const json out = json::parse(ReadFile(dir.File("out.json")), nullptr, false);
  EXPECT_FALSE(out.is_discarded());
  if (out.is_discarded()) return out;
  EXPECT_EQ(out["runs_resumed"].get<int>(), static_cast<int>(before.size())) << "a finished run was not read back";
  figures->runs_total = out["runs_resumed"].get<int>() + out["runs_simulated"].get<int>();
  EXPECT_EQ(static_cast<int>(RunFiles(dir).size()), figures->runs_total);
  // Killed writers' temporary files are cleared by the rerun.
  EXPECT_TRUE(Temporaries(dir).empty()) << Temporaries(dir).front();
  return out;
}

json Reference(const std::string& config, const TempDir& dir, double* wall_s) {
  const auto start = Clock::now();
  const ProgramOutput r = RunPelletcal({"calibrate", "--config", config, "--measurements", kMeasured, "--archive",
                                        dir.File("campaign.h5"), "--format", "json", "--jobs", "2"});
  *wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 4) << r.err;
  return json::parse(r.out);
}

void Report(const char* name, const KillFigures& f, double reference_s) {
  std::printf("[ figures  ] %s: %d kills (%d random, %d during an archive rebuild, %d during the final report; "
              "%d random moments came after the end), %d runs, 0 lost; reference campaign %.1f s, all kills and "
              "resumes %.1f s\n",
              name, f.kills, f.random_kills, f.during_archive, f.during_report, f.finished_early, f.runs_total,
              reference_s, f.wall_s);
}

TEST(CrashSafety, KilledAtRandomMomentsLosesNoRunAndGivesTheSameTable) {
  TempDir reference_dir, dir;
  const std::string config = OneRoundConfig(reference_dir);
  double reference_s = 0;
  const json reference = Reference(config, reference_dir, &reference_s);
  KillFigures figures;
  const json resumed = KillAndResume(config, dir, false, KillPlan(10), reference_s, 20261216u, &figures);
  Report("threads, --jobs 2", figures, reference_s);
  EXPECT_GE(figures.kills, 10);
  EXPECT_EQ(figures.during_archive, 2);
  EXPECT_EQ(figures.during_report, 1);
  EXPECT_EQ(figures.runs_total, reference["runs_simulated"].get<int>());
  EXPECT_EQ(Comparable(resumed), Comparable(reference));
}

TEST(CrashSafety, UnderMpirunKilledAtRandomMomentsLosesNoRunAndGivesTheSameTable) {
  if (!MpirunWorks()) GTEST_SKIP() << "mpirun not installed or not working";
  TempDir reference_dir, dir;
  const std::string config = OneRoundConfig(reference_dir);
  double reference_s = 0;
  const json reference = Reference(config, reference_dir, &reference_s);
  // One worker rank simulates: the campaign takes about twice the two-thread time.
  KillFigures figures;
  const json resumed = KillAndResume(config, dir, true, KillPlan(8), 2 * reference_s, 7u, &figures);
  Report("mpirun -np 2", figures, reference_s);
  EXPECT_GE(figures.kills, 10);
  EXPECT_EQ(figures.during_archive, 2);
  EXPECT_EQ(figures.during_report, 1);
  EXPECT_EQ(figures.runs_total, reference["runs_simulated"].get<int>());
  EXPECT_EQ(Comparable(resumed), Comparable(reference));
}

// The processes of `list` still running (zombies excluded), after a grace of `grace`.
std::vector<pid_t> StillRunning(const std::vector<ProcInfo>& list, std::chrono::seconds grace) {
  const auto deadline = Clock::now() + grace;
  for (;;) {
    std::vector<pid_t> alive;
    for (const ProcInfo& p : AllProcesses())
      for (const ProcInfo& t : list)
        if (p.pid == t.pid && p.state != 'Z' && p.state != 'X') alive.push_back(p.pid);
    if (alive.empty() || Clock::now() > deadline) return alive;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

// Waits until the journal holds at least `runs` finished runs.
bool WaitForRuns(const TempDir& dir, std::size_t runs, pid_t pid) {
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  while (RunFiles(dir).size() < runs && Clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return RunFiles(dir).size() >= runs;
}

// Exit status of `pid` once it ends (-1 if still running after `timeout`, then killed).
int WaitExit(pid_t pid, std::chrono::seconds timeout) {
  const auto deadline = Clock::now() + timeout;
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) != pid) {
    if (Clock::now() > deadline) {
      KillTree(pid);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// Ctrl-C under mpirun. Open MPI starts every rank in a process group of its own, so a
// terminal's Ctrl-C reaches mpirun alone, which sends SIGTERM to the ranks and itself ends
// with 1 whatever they return (its own rule); a scheduler's or `kill -INT` on the job's
// processes reaches the ranks. Both must leave the journal intact and every process gone;
// with SIGINT on the ranks the job ends with pelletcal's 130.
TEST(CrashSafety, CtrlCUnderMpirunExits130WithTheJournalIntact) {
  if (!MpirunWorks()) GTEST_SKIP() << "mpirun not installed or not working";
  TempDir reference_dir, dir;
  const std::string config = OneRoundConfig(reference_dir);
  double reference_s = 0;
  const json reference = Reference(config, reference_dir, &reference_s);

  // SIGINT on every rank (not mpirun): the workers cancel their run, rank 0 saves the
  // archive and ends with 130, which mpirun passes on.
  pid_t pid = Start(CampaignArgv(config, dir, true), {}, dir.File("log.txt"));
  ASSERT_TRUE(WaitForRuns(dir, 3, pid)) << ReadFile(dir.File("log.txt"));
  std::vector<ProcInfo> job = Tree(pid);
  ASSERT_GE(job.size(), 3u) << "mpirun and two ranks";
  for (const ProcInfo& p : job)
    if (p.pid != pid) kill(p.pid, SIGINT);
  const int code = WaitExit(pid, std::chrono::seconds(60));
  EXPECT_EQ(code, 130) << ReadFile(dir.File("log.txt"));
  EXPECT_TRUE(StillRunning(job, std::chrono::seconds(5)).empty()) << "a rank outlived the job";
  const std::set<std::string> after_ranks = RunFiles(dir);
  EXPECT_GE(after_ranks.size(), 3u);
  EXPECT_TRUE(Temporaries(dir).empty()) << "a cancelled run left " << Temporaries(dir).front();
  EXPECT_NE(ReadFile(dir.File("log.txt")).find("finished runs are kept in the journal"), std::string::npos)
      << ReadFile(dir.File("log.txt"));

  // Ctrl-C at the terminal: SIGINT to mpirun's process group (mpirun only).
  pid = Start(CampaignArgv(config, dir, true), {}, dir.File("log.txt"));
  ASSERT_TRUE(WaitForRuns(dir, after_ranks.size() + 2, pid)) << ReadFile(dir.File("log.txt"));
  job = Tree(pid);
  kill(-pid, SIGINT);
  const int mpirun_code = WaitExit(pid, std::chrono::seconds(60));
  EXPECT_NE(mpirun_code, -1) << "mpirun still running 60 s after Ctrl-C";
  EXPECT_TRUE(StillRunning(job, std::chrono::seconds(5)).empty()) << "a rank outlived the job";
  EXPECT_NE(mpirun_code, 0);
  std::printf("[ figures  ] Ctrl-C to mpirun: exit %d (Open MPI's own code); SIGINT to the ranks: exit %d\n",
              mpirun_code, code);
  const std::set<std::string> after_terminal = RunFiles(dir);
  for (const std::string& f : after_ranks) EXPECT_TRUE(after_terminal.count(f)) << "lost " << f;

  // The journal is intact: the rerun reads every run back and ends with the reference table.
  // It is the same command (with its -o), as a user would run it: mpirun may have killed rank 0
  // while it wrote out.json under its temporary name, and the command that writes out.json
  // again removes a dead process's temporary of it.
  const ProgramOutput resumed = RunPelletcal({"calibrate", "--config", config, "--measurements", kMeasured,
                                              "--archive", dir.File("campaign.h5"), "--format", "json", "--jobs", "2",
                                              "-o", dir.File("out.json")});
  ASSERT_TRUE(resumed.exit_code == 0 || resumed.exit_code == 4) << resumed.err;
  const json out = json::parse(ReadFile(dir.File("out.json")));
  EXPECT_EQ(out["runs_resumed"].get<int>(), static_cast<int>(after_terminal.size()));
  EXPECT_EQ(Comparable(out), Comparable(reference));
  EXPECT_TRUE(Temporaries(dir).empty()) << Temporaries(dir).front();
}

}  // namespace
}  // namespace pelletcal::testing
