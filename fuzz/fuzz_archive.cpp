// Fuzz target: reading a campaign's run files (the journal) and archive, as a resumed campaign
// does. A corrupt or truncated file must be reported unreadable (LoadRun false, then the run is
// simulated again) or raise an error; a crash or a sanitizer report is a finding.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <hdf5.h>

#include "campaign_archive.h"
#include "common.h"
#include "fuzz_support.h"

using namespace pelletcal;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // the library's error stack printout
    return true;
  }();
  (void)quiet;
  const std::string path = fuzz::WriteScratch(data, size, ".h5");
  cli::RunRecord record;
  try {
    (void)cli::LoadRun(path, "d1-001", core::QuasiStaticCriteria{}, &record);
  } catch (const std::exception&) {
  }
  try {
    (void)cli::ReadArchiveDecisions(path);
  } catch (const std::exception&) {
  }
  // The output-path check judges an existing file at --archive or simulate -o by its markers.
  (void)cli::ClassifyHdf5File(path);
  return 0;
}
