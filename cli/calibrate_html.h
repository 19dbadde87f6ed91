// The calibration campaign's HTML report: compact tables that fit a 1 400 px window (one row per
// moisture content for the parameters, one per moisture content and response for the deltas),
// a contents list, parameter-against-moisture plots with the trend lines, the responses and
// curves, the resolution check, and each moisture content's response surfaces folded away.
#pragma once

#include <string>
#include <vector>

#include "pelletcal/calibration/campaign.h"
#include "pelletcal/calibration/resolution.h"

namespace pelletcal::cli {

std::string CalibrationHtmlReport(const calibration::CampaignResult& result, const calibration::CampaignPlan& plan,
                                  const std::vector<calibration::ParameterTrend>& trends,
                                  const std::vector<calibration::ResolutionCheck>& resolution,
                                  const std::string& inputs);

}  // namespace pelletcal::cli
