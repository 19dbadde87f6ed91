#include "mpi_runs.h"

#include <chrono>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <stdexcept>
#include <thread>

#ifdef PELLETCAL_HAVE_MPI
// The C API only: the deprecated C++ bindings would need another library.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>

#include "common.h"
#include "hdf5_output.h"
#include "pelletcal/core/simulate.h"
#include "sim_config.h"
#endif

namespace pelletcal::cli {
namespace {
MpiSession g_session;

#ifdef PELLETCAL_HAVE_MPI
constexpr int kTagWork = 1, kTagStop = 2, kTagDone = 3;

void SendText(const std::string& text, int destination, int tag) {
  MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, destination, tag, MPI_COMM_WORLD);
}

std::string ReceiveText(int source, int tag, MPI_Status* status) {
  MPI_Status probe;
  MPI_Probe(source, tag, MPI_COMM_WORLD, &probe);
  int count = 0;
  MPI_Get_count(&probe, MPI_CHAR, &count);
  std::string text(static_cast<std::size_t>(count), '\0');
  MPI_Recv(text.data(), count, MPI_CHAR, probe.MPI_SOURCE, probe.MPI_TAG, MPI_COMM_WORLD, status);
  return text;
}
#endif
}  // namespace

const MpiSession& CurrentMpiSession() { return g_session; }

MpiSession StartMpi(int* argc, char*** argv) {
#ifdef PELLETCAL_HAVE_MPI
  // Only under a launcher: a plain start stays a single process without touching MPI.
  if (std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK")) {
    int provided = 0;
    MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &g_session.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &g_session.size);
  }
#else
  (void)argc;
  (void)argv;
#endif
  return g_session;
}

void StopMpi(const MpiSession& session) {
#ifdef PELLETCAL_HAVE_MPI
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) return;
  if (session.rank == 0)
    for (int r = 1; r < session.size; ++r) SendText("", r, kTagStop);
  MPI_Finalize();
#else
  (void)session;
#endif
}

int RunMpiWorker() {
#ifdef PELLETCAL_HAVE_MPI
  // Signals only set the flag the engine polls: a run is cancelled cleanly (no partial run
  // file) and the worker waits for rank 0's stop, so every rank finalises MPI.
  InterruptGuard interrupt_guard;
  for (;;) {
    MPI_Status status;
    MPI_Probe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &status);
    const std::string message = ReceiveText(0, status.MPI_TAG, &status);
    if (status.MPI_TAG == kTagStop) return 0;
    // message = key \n journal path \n TOML
    const auto first = message.find('\n');
    const auto second = message.find('\n', first + 1);
    const std::string key = message.substr(0, first);
    const std::string path = message.substr(first + 1, second - first - 1);
    std::string error;
    try {
      const SimulateInputs inputs = ParseSimulateConfig(message.substr(second + 1), key);
      core::RunCallbacks callbacks;
      callbacks.should_cancel = [] { return InterruptRequested(); };
      core::SimulationResult result =
          InterruptRequested() ? core::SimulationResult{} : core::RunTpaSimulation(inputs.simulation, callbacks);
      if (InterruptRequested() || result.status == core::RunStatus::kCancelled) {
        error = kRunCancelled;
      } else {
        if (result.status == core::RunStatus::kInvalidConfig) throw std::runtime_error(result.message);
        WriteSimulationFile(path, inputs, result, [] { return InterruptRequested(); });
        if (InterruptRequested() && !std::filesystem::exists(path)) error = kRunCancelled;
      }
    } catch (const std::exception& e) {
      error = e.what();
      if (error.empty()) error = "failed";
    }
    SendText(error, 0, kTagDone);
  }
#else
  return 0;
#endif
}

void RunOnWorkers(const std::vector<RemoteRun>& runs,
                  const std::function<void(std::size_t, const std::string&)>& on_done,
                  const std::function<bool()>& interrupted) {
#ifdef PELLETCAL_HAVE_MPI
  std::deque<int> idle;
  for (int r = 1; r < g_session.size; ++r) idle.push_back(r);
  std::vector<std::size_t> running(static_cast<std::size_t>(g_session.size), 0);
  std::size_t next = 0, in_flight = 0;
  while (in_flight > 0 || (next < runs.size() && !interrupted())) {
    while (!idle.empty() && next < runs.size() && !interrupted()) {
      const int worker = idle.front();
      idle.pop_front();
      const RemoteRun& run = runs[next];
      SendText(run.key + "\n" + run.journal_path + "\n" + run.config_toml, worker, kTagWork);
      running[static_cast<std::size_t>(worker)] = next++;
      ++in_flight;
    }
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, kTagDone, MPI_COMM_WORLD, &flag, &status);
    if (!flag) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      continue;
    }
    const std::string error = ReceiveText(status.MPI_SOURCE, kTagDone, &status);
    --in_flight;
    idle.push_back(status.MPI_SOURCE);
    on_done(running[static_cast<std::size_t>(status.MPI_SOURCE)], error);
  }
#else
  (void)runs;
  (void)on_done;
  (void)interrupted;
  throw std::logic_error("RunOnWorkers called without MPI support");
#endif
}

}  // namespace pelletcal::cli
