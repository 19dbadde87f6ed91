// Running campaign simulations on the ranks of an MPI job (`mpirun -np N pelletcal calibrate
// ...`). Rank 0 parses the command, coordinates and writes every output; ranks 1..N-1 only
// simulate: each receives a run (its resolved configuration as TOML and the journal path),
// runs it, writes the run file there (a file system shared by all ranks is assumed, as on
// any cluster) and reports back. Without MPI support, or outside mpirun, everything here is
// a single-process no-op.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace pelletcal::cli {

struct MpiSession {
  int rank = 0;
  int size = 1;
  bool Distributed() const { return size > 1; }
};

// Initialises MPI when the process was started by mpirun (and MPI support is built in).
MpiSession StartMpi(int* argc, char*** argv);
// Rank 0: tells the workers to stop; every rank: finalises MPI.
void StopMpi(const MpiSession& session);
// The loop of ranks > 0: returns the exit code once rank 0 says stop. Ctrl-C or SIGTERM on a
// worker (mpirun sends SIGTERM to every rank when it is interrupted) cancels its run in
// flight, which is answered with kRunCancelled and leaves no run file.
int RunMpiWorker();
// A worker's answer for a run it cancelled on Ctrl-C / SIGTERM: not a failure, not finished.
inline constexpr const char* kRunCancelled = "\x01" "cancelled";
// The session of this process (size 1 outside mpirun).
const MpiSession& CurrentMpiSession();

struct RemoteRun {
  std::string key;
  std::string journal_path;   // where the worker writes the run file
  std::string config_toml;    // SimulateInputsToToml of the run's inputs
};
// Rank 0: runs `runs` on the workers, at most one per worker at a time. `on_done(i, error)`
// is called as each finishes (error empty on success). Stops dispatching when `interrupted`
// returns true and returns after the runs in flight have answered.
void RunOnWorkers(const std::vector<RemoteRun>& runs,
                  const std::function<void(std::size_t, const std::string&)>& on_done,
                  const std::function<bool()>& interrupted);

}  // namespace pelletcal::cli
