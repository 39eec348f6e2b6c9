#include "proxbase/hil_sim/study_chart.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace proxbase::hil_sim {

using namespace personalize;

namespace {

struct Condition {
  const char* key;    // data-condition attribute
  const char* label;  // legend text
  const char* colour;
};
constexpr std::array<Condition, 3> kConditions{{{"general", "general model", "#8c8c8c"},
                                                {"ft_atl", "FT-ATL", "#1f77b4"},
                                                {"ft_rs", "FT-RS", "#ff7f0e"}}};

// Layout, px.
constexpr double kLeft = 70, kRight = 20, kTop = 80, kPanelHeight = 220, kPanelGap = 70,
                 kBottom = 50, kBar = 9, kGroupGap = 10;
constexpr int kTicks = 5;

struct Panel {
  const char* id;
  const char* title;
  const char* unit;
  double (*value)(const ConditionResult&);
};
constexpr std::array<Panel, 2> kPanels{
    {{"mae", "Test score MAE (score points)", "", [](const ConditionResult& c) { return c.mae; }},
     {"comfort_cm", "Comfort-distance error vs the test stops (cm)", " cm",
      [](const ConditionResult& c) { return c.comfort_cm; }}}};

const ConditionResult& condition_of(const PersonResult& p, std::size_t k) {
  return k == 0 ? p.general : (k == 1 ? p.atl : p.rs);
}

// Smallest 1, 2, 2.5 or 5 times a power of ten that is >= v (1 for v <= 0 or non-finite).
double nice_ceiling(double v) {
  if (!(v > 0) || !std::isfinite(v)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (m * p >= v * (1 - 1e-12)) return m * p;
  return 10.0 * p;
}

std::string num(double v, int digits = 2) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(digits);
  os << v;
  return os.str();
}

// The SVG element and its white background: the start of every chart of the report.
void svg_open(std::ostringstream& os, double width, double height) {
  os << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
     << "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" << num(width)
     << "\" height=\"" << num(height) << "\" viewBox=\"0 0 " << num(width) << ' ' << num(height)
     << "\" font-family=\"sans-serif\">\n"
     << "<rect x=\"0\" y=\"0\" width=\"" << num(width) << "\" height=\"" << num(height)
     << "\" fill=\"#fff\"/>\n";
}

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

void write_panel(std::ostream& os, const StudyResult& r, const Panel& panel, double top,
                 double plot_width) {
  double largest = 0;
  for (const auto& p : r.people)
    for (std::size_t k = 0; k < kConditions.size(); ++k) {
      const double v = panel.value(condition_of(p, k));
      if (std::isfinite(v)) largest = std::max(largest, v);
    }
  const double axis_max = nice_ceiling(largest);
  const double base = top + kPanelHeight;
  const double px_per_unit = kPanelHeight / axis_max;
  os << "<g class=\"panel\" id=\"" << panel.id << "\" data-axis-max=\"" << axis_max
     << "\" data-baseline=\"" << num(base) << "\" data-px-per-unit=\"" << px_per_unit << "\">\n"
     << "<text class=\"panel-title\" x=\"" << num(kLeft) << "\" y=\"" << num(top - 12)
     << "\" font-size=\"14\" font-weight=\"bold\">" << escape(panel.title) << "</text>\n";
  // Value axis with gridlines.
  for (int t = 0; t <= kTicks; ++t) {
    const double v = axis_max * t / kTicks;
    const double y = base - v * px_per_unit;
    os << "<line class=\"grid\" x1=\"" << num(kLeft) << "\" y1=\"" << num(y) << "\" x2=\""
       << num(kLeft + plot_width) << "\" y2=\"" << num(y)
       << "\" stroke=\"#e0e0e0\" stroke-width=\"1\"/>\n"
       << "<text class=\"tick\" x=\"" << num(kLeft - 6) << "\" y=\"" << num(y + 4)
       << "\" font-size=\"11\" text-anchor=\"end\">" << num(v, axis_max < 5 ? 1 : 0) << "</text>\n";
  }
  os << "<line class=\"axis\" x1=\"" << num(kLeft) << "\" y1=\"" << num(top) << "\" x2=\""
     << num(kLeft) << "\" y2=\"" << num(base) << "\" stroke=\"#000\" stroke-width=\"1\"/>\n"
     << "<line class=\"axis\" x1=\"" << num(kLeft) << "\" y1=\"" << num(base) << "\" x2=\""
     << num(kLeft + plot_width) << "\" y2=\"" << num(base)
     << "\" stroke=\"#000\" stroke-width=\"1\"/>\n";
  const double group = kConditions.size() * kBar + kGroupGap;
  for (std::size_t i = 0; i < r.people.size(); ++i) {
    const auto& p = r.people[i];
    const double x0 = kLeft + kGroupGap / 2 + static_cast<double>(i) * group;
    os << "<g class=\"person\" data-person=\"" << p.profile.id << "\">\n";
    for (std::size_t k = 0; k < kConditions.size(); ++k) {
      const double v = panel.value(condition_of(p, k));
      const double h = std::isfinite(v) ? std::clamp(v, 0.0, axis_max) * px_per_unit : 0.0;
      os << "<rect class=\"bar\" data-condition=\"" << kConditions[k].key << "\" data-value=\""
         << (std::isfinite(v) ? num(v, 4) : std::string("NaN")) << "\" x=\""
         << num(x0 + static_cast<double>(k) * kBar) << "\" y=\"" << num(base - h, 4)
         << "\" width=\"" << num(kBar - 1) << "\" height=\"" << num(h, 4) << "\" fill=\""
         << kConditions[k].colour << "\"><title>person " << p.profile.id << ", "
         << kConditions[k].label << ": "
         << (std::isfinite(v) ? num(v, 2) + panel.unit : std::string("n/a")) << "</title></rect>\n";
    }
    os << "<text class=\"person-label\" x=\"" << num(x0 + kConditions.size() * kBar / 2.0)
       << "\" y=\"" << num(base + 16) << "\" font-size=\"11\" text-anchor=\"middle\">"
       << p.profile.id << "</text>\n</g>\n";
  }
  os << "<text class=\"axis-label\" x=\"" << num(kLeft + plot_width / 2) << "\" y=\""
     << num(base + 34) << "\" font-size=\"12\" text-anchor=\"middle\">person</text>\n</g>\n";
}

}  // namespace

std::string study_chart_svg(const StudyResult& r) {
  const double group = kConditions.size() * kBar + kGroupGap;
  const double plot_width = std::max(1.0, static_cast<double>(r.people.size())) * group;
  const double width = kLeft + plot_width + kRight;
  const double height =
      kTop + kPanels.size() * kPanelHeight + (kPanels.size() - 1) * kPanelGap + kBottom;
  std::ostringstream os;
  svg_open(os, width, height);
  os << "<text class=\"title\" x=\"" << num(kLeft) << "\" y=\"22\" font-size=\"16\">"
     << escape("Personalisation study: " + std::to_string(r.people.size()) + " people, seed " +
               std::to_string(r.options.seed) + ", " + std::to_string(r.options.training_trials) +
               " training trials per condition")
     << "</text>\n";
  // Legend, top right.
  double lx = std::max(kLeft, width - kRight - 330);
  os << "<g class=\"legend\">\n";
  for (const auto& c : kConditions) {
    os << "<rect x=\"" << num(lx) << "\" y=\"30\" width=\"12\" height=\"12\" fill=\"" << c.colour
       << "\"/>\n<text x=\"" << num(lx + 16) << "\" y=\"40\" font-size=\"12\">" << c.label
       << "</text>\n";
    lx += 110;
  }
  os << "</g>\n";
  for (std::size_t k = 0; k < kPanels.size(); ++k)
    write_panel(os, r, kPanels[k], kTop + static_cast<double>(k) * (kPanelHeight + kPanelGap),
                plot_width);
  os << "</svg>\n";
  return os.str();
}

namespace {

// Scatter layout, px.
constexpr double kScatterLeft = 70, kScatterTop = 60, kScatterWidth = 480, kScatterHeight = 320,
                 kScatterRight = 150, kScatterBottom = 60, kDot = 4;

void write_file(const std::filesystem::path& path, const std::string& text, const char* who) {
  std::ofstream out(path);
  out << text;
  out.close();
  if (!out) throw std::runtime_error(std::string(who) + ": cannot write " + path.string());
}

}  // namespace

std::string bearing_spread_chart_svg(const StudyResult& r) {
  struct Series {
    const char* key;
    const char* label;
    const char* colour;
    const ConditionResult& (*of)(const PersonResult&);
  };
  const std::array<Series, 2> series{
      {{"ft_atl", "FT-ATL", kConditions[1].colour, [](const PersonResult& p) -> const ConditionResult& { return p.atl; }},
       {"ft_rs", "FT-RS", kConditions[2].colour, [](const PersonResult& p) -> const ConditionResult& { return p.rs; }}}};
  double max_x = 0, max_y = 0;
  for (const auto& p : r.people)
    for (const auto& s : series) {
      const auto& c = s.of(p);
      if (std::isfinite(c.bearing_sd_deg)) max_x = std::max(max_x, c.bearing_sd_deg);
      if (std::isfinite(c.mae)) max_y = std::max(max_y, c.mae);
    }
  const double axis_x = nice_ceiling(max_x), axis_y = nice_ceiling(max_y);
  const double x0 = kScatterLeft, y0 = kScatterTop + kScatterHeight;  // the origin
  const double width = kScatterLeft + kScatterWidth + kScatterRight;
  const double height = kScatterTop + kScatterHeight + kScatterBottom;
  std::ostringstream os;
  svg_open(os, width, height);
  os << "<text class=\"title\" x=\"" << num(kScatterLeft) << "\" y=\"22\" font-size=\"15\">"
     << "Training-bearing spread vs fine-tuned test MAE</text>\n"
     << "<text class=\"subtitle\" x=\"" << num(kScatterLeft) << "\" y=\"40\" font-size=\"12\">"
     << escape(std::to_string(r.people.size()) + " people, one point per person and condition; "
               "Spearman r = " + num(r.summary.spread_vs_mae.r) + ", p = " +
               num(r.summary.spread_vs_mae.p_two_sided, 3))
     << "</text>\n<g class=\"plot\" data-axis-max-x=\"" << axis_x << "\" data-axis-max-y=\""
     << axis_y << "\" data-origin-x=\"" << num(x0) << "\" data-origin-y=\"" << num(y0)
     << "\" data-width=\"" << num(kScatterWidth) << "\" data-height=\"" << num(kScatterHeight)
     << "\">\n";
  for (int t = 0; t <= kTicks; ++t) {
    const double vx = axis_x * t / kTicks, vy = axis_y * t / kTicks;
    const double px = x0 + kScatterWidth * t / kTicks, py = y0 - kScatterHeight * t / kTicks;
    os << "<line class=\"grid\" x1=\"" << num(x0) << "\" y1=\"" << num(py) << "\" x2=\""
       << num(x0 + kScatterWidth) << "\" y2=\"" << num(py) << "\" stroke=\"#e0e0e0\"/>\n"
       << "<text class=\"tick\" x=\"" << num(x0 - 6) << "\" y=\"" << num(py + 4)
       << "\" font-size=\"11\" text-anchor=\"end\">" << num(vy, axis_y < 5 ? 1 : 0) << "</text>\n"
       << "<line class=\"grid\" x1=\"" << num(px) << "\" y1=\"" << num(kScatterTop) << "\" x2=\""
       << num(px) << "\" y2=\"" << num(y0) << "\" stroke=\"#e0e0e0\"/>\n"
       << "<text class=\"tick\" x=\"" << num(px) << "\" y=\"" << num(y0 + 16)
       << "\" font-size=\"11\" text-anchor=\"middle\">" << num(vx, axis_x < 5 ? 1 : 0) << "</text>\n";
  }
  os << "<line class=\"axis\" x1=\"" << num(x0) << "\" y1=\"" << num(kScatterTop) << "\" x2=\""
     << num(x0) << "\" y2=\"" << num(y0) << "\" stroke=\"#000\"/>\n"
     << "<line class=\"axis\" x1=\"" << num(x0) << "\" y1=\"" << num(y0) << "\" x2=\""
     << num(x0 + kScatterWidth) << "\" y2=\"" << num(y0) << "\" stroke=\"#000\"/>\n"
     << "<text class=\"axis-label\" x=\"" << num(x0 + kScatterWidth / 2) << "\" y=\""
     << num(y0 + 40) << "\" font-size=\"12\" text-anchor=\"middle\">sd of the training bearings "
        "(deg)</text>\n"
     << "<text class=\"axis-label\" x=\"18\" y=\"" << num(kScatterTop + kScatterHeight / 2)
     << "\" font-size=\"12\" text-anchor=\"middle\" transform=\"rotate(-90 18 "
     << num(kScatterTop + kScatterHeight / 2) << ")\">FT test MAE (score points)</text>\n";
  for (const auto& s : series)
    for (const auto& p : r.people) {
      const auto& c = s.of(p);
      if (!std::isfinite(c.bearing_sd_deg) || !std::isfinite(c.mae)) continue;
      const double cx = x0 + std::clamp(c.bearing_sd_deg, 0.0, axis_x) / axis_x * kScatterWidth;
      const double cy = y0 - std::clamp(c.mae, 0.0, axis_y) / axis_y * kScatterHeight;
      os << "<circle class=\"point\" data-condition=\"" << s.key << "\" data-person=\""
         << p.profile.id << "\" data-x=\"" << num(c.bearing_sd_deg, 4) << "\" data-y=\""
         << num(c.mae, 4) << "\" cx=\"" << num(cx, 4) << "\" cy=\"" << num(cy, 4) << "\" r=\""
         << num(kDot) << "\" fill=\"" << s.colour << "\" fill-opacity=\"0.8\"><title>person "
         << p.profile.id << ", " << s.label << ": bearing sd " << num(c.bearing_sd_deg, 1)
         << " deg, MAE " << num(c.mae) << "</title></circle>\n";
    }
  os << "</g>\n<g class=\"legend\">\n";
  double ly = kScatterTop + 10;
  for (const auto& s : series) {
    os << "<circle cx=\"" << num(x0 + kScatterWidth + 24) << "\" cy=\"" << num(ly) << "\" r=\""
       << num(kDot + 1) << "\" fill=\"" << s.colour << "\"/>\n<text x=\""
       << num(x0 + kScatterWidth + 34) << "\" y=\"" << num(ly + 4) << "\" font-size=\"12\">"
       << s.label << "</text>\n";
    ly += 20;
  }
  os << "</g>\n</svg>\n";
  return os.str();
}

void write_bearing_spread_chart(const StudyResult& r, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  write_file(dir / kBearingSpreadChartFile, bearing_spread_chart_svg(r), "write_bearing_spread_chart");
}

void write_study_chart(const StudyResult& r, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const auto path = dir / kStudyChartFile;
  std::ofstream out(path);
  out << study_chart_svg(r);
  out.close();
  if (!out) throw std::runtime_error("write_study_chart: cannot write " + path.string());
}

}  // namespace proxbase::hil_sim
