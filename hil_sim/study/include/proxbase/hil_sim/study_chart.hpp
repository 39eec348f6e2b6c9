// The study report's per-person bar chart: one hand-written SVG file, no
// plotting dependency. Two panels share the person axis: the test-score MAE and the comfort-
// distance error (cm, against the person's test stops) of the general model, FT-ATL and FT-RS,
// one group of three bars per person, with value axes, tick labels, person labels and a legend.
// Bar heights are linear in the value from 0 (the panel's baseline) to the panel's axis maximum
// (a "nice" number >= the largest value), so bars are comparable within a panel.
#pragma once

#include <filesystem>
#include <string>

#include "proxbase/hil_sim/study.hpp"

namespace proxbase::hil_sim {

inline constexpr const char* kStudyChartFile = "study_chart.svg";
// The study's post-hoc chart: why RS did as well as ATL. One point per person and condition:
// x = sd of that condition's training bearings (deg), y = the fine-tuned model's test MAE;
// ATL and RS in two colours, linear axes from 0 to a "nice" maximum.
inline constexpr const char* kBearingSpreadChartFile = "bearing_spread_chart.svg";

// The SVG document (for tests and for embedding).
std::string study_chart_svg(const StudyResult& result);

// Writes dir / kStudyChartFile (dir created if needed). Throws std::runtime_error when the file
// cannot be written.
void write_study_chart(const StudyResult& result, const std::filesystem::path& dir);

std::string bearing_spread_chart_svg(const StudyResult& result);
void write_bearing_spread_chart(const StudyResult& result, const std::filesystem::path& dir);

}  // namespace proxbase::hil_sim
