// Fuzz target: the CSV readers of designs and measurements. The first byte picks the reader:
// the plain table (ReadCsvTable and ReadCsvHeader), a design with factors X1, X2 and response
// Y (anova, optimize), or the measured TPA table against the test campaign's plan. Bad input
// must end in UserError; anything else is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "campaign_config.h"
#include "common.h"
#include "design_data.h"
#include "fuzz_support.h"

using namespace pelletcal;

namespace {
const cli::CampaignConfig& TestCampaign() {
  static const cli::CampaignConfig config = cli::LoadCampaignConfig(PELLETCAL_FUZZ_DATA_DIR "/calibrate/campaign.toml");
  return config;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const int reader = data[0] % 3;
  const std::string path = fuzz::WriteScratch(data + 1, size - 1, ".csv");
  try {
    switch (reader) {
      case 0: {
        (void)cli::ReadCsvHeader(path);
        const cli::Table t = cli::ReadCsvTable(path);
        for (const auto& name : t.columns) (void)t.Column(name);
        break;
      }
      case 1: {
        cli::CodingOptions coding;
        (void)cli::LoadDesignData(path, {"X1", "X2"}, {"Y"}, coding);
        break;
      }
      default: (void)cli::LoadMeasurements(path, TestCampaign().plan); break;
    }
  } catch (const cli::UserError&) {
  }
  return 0;
}
