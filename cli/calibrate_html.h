// The calibration campaign's HTML report: compact tables that fit a 1 400 px window (one row per
// moisture content for the parameters, one per moisture content and response for the deltas),
// a contents list, parameter-against-moisture plots with the trend lines, the responses and
// curves, the resolution check, and each moisture content's response surfaces folded away.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "pelletcal/calibration/campaign.h"
#include "pelletcal/calibration/curve_band.h"
#include "pelletcal/calibration/resolution.h"

namespace pelletcal::cli {

// A measured force-displacement curve (`calibrate --measured-curve M=FILE`) against the pellets
// of moisture content M's reported point.
struct MeasuredCurveComparison {
  std::string file;
  calibration::CurveDistance distance;
};
using MeasuredCurves = std::map<int, MeasuredCurveComparison>;  // by moisture content (%)

std::string CalibrationHtmlReport(const calibration::CampaignResult& result, const calibration::CampaignPlan& plan,
                                  const std::vector<calibration::ParameterTrend>& trends,
                                  const std::vector<calibration::ResolutionCheck>& resolution,
                                  const std::string& inputs, const MeasuredCurves& curves = {});

}  // namespace pelletcal::cli
