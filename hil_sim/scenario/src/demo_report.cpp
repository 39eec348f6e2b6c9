#include "proxbase/hil_sim/demo_report.hpp"

#include <proxbase/common/angles.hpp>

#include <cmath>
#include <cstdio>
#include <ostream>
#include <sstream>

namespace proxbase::hil_sim {
namespace {

std::string format(const char* fmt, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, a);
  return buf;
}

}  // namespace

void print_table(const DemoReport& report, std::ostream& out) {
  out << "kind          bearing  predicted  target   halt     error    latency  reason\n"
         "              [deg]    [m]        [m]      [m]      [cm]     [ms]\n";
  for (const auto& a : report.approaches) {
    const double target = a.kind == "user_stop" ? a.user_preferred_m : a.predicted_comfort_m;
    char line[256];
    std::snprintf(line, sizeof line, "%-13s %7.1f  %9.3f  %7.3f  %7.3f  %+7.2f  %7s  %s%s\n",
                  a.kind.c_str(), a.bearing_deg, a.predicted_comfort_m, target, a.halt_distance_m,
                  a.error_m * 100.0,
                  a.stop_latency_ms < 0 ? "-" : format("%.1f", a.stop_latency_ms).c_str(),
                  a.stop_reason.c_str(), a.ok ? "" : "  <-- UNEXPECTED");
    out << line;
  }
}

nlohmann::json to_json(const DemoReport& report) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& a : report.approaches) {
    rows.push_back({{"kind", a.kind},
                    {"bearing_deg", a.bearing_deg},
                    {"predicted_comfort_distance_m", a.predicted_comfort_m},
                    {"user_preferred_distance_m", a.user_preferred_m},
                    {"halt_distance_m", a.halt_distance_m},
                    {"odometry_halt_distance_m", a.odometry_halt_distance_m},
                    {"error_m", a.error_m},
                    {"stop_latency_ms", a.stop_latency_ms < 0 ? nlohmann::json(nullptr)
                                                              : nlohmann::json(a.stop_latency_ms)},
                    {"stop_reason", a.stop_reason},
                    {"ok", a.ok}});
  }
  return {{"tau", report.tau},
          {"comfort_radius_profile_m", report.profile_m},
          {"approaches", rows}};
}

std::string render_svg(const DemoReport& report) {
  // Person at the centre, facing up the page (+x of the person frame is "up", +y "left").
  constexpr double kSize = 640.0, kCentre = kSize / 2.0, kScale = 120.0;  // px per m
  auto px = [&](PersonFramePoint p) {
    return std::pair{kCentre - p.y * kScale, kCentre - p.x * kScale};
  };
  std::ostringstream svg;
  svg << "<svg xmlns='http://www.w3.org/2000/svg' width='" << kSize << "' height='" << kSize + 40
      << "' font-family='sans-serif' font-size='12'>\n"
      << "<rect width='100%' height='100%' fill='white'/>\n";
  for (int r = 1; r <= 2; ++r) {
    svg << "<circle cx='" << kCentre << "' cy='" << kCentre << "' r='" << r * kScale
        << "' fill='none' stroke='#ddd'/>\n<text x='" << kCentre + 3 << "' y='"
        << kCentre - r * kScale - 3 << "' fill='#999'>" << r << " m</text>\n";
  }
  svg << "<polygon fill='#cde4ff' fill-opacity='0.5' stroke='#3a7bd5' stroke-width='2' points='";
  for (int k = 0; k < 36; ++k) {
    const double b = deg_to_rad(k * 10.0);
    const auto [x, y] = px({report.profile_m[k] * std::cos(b), report.profile_m[k] * std::sin(b)});
    svg << x << ',' << y << ' ';
  }
  svg << "'/>\n";
  for (const auto& a : report.approaches) {
    const char* colour = a.kind == "user_stop" ? "#d55e00" : "#009e73";
    svg << "<polyline fill='none' stroke='" << colour << "' stroke-width='1.5' points='";
    for (const auto& p : a.trajectory) {
      const auto [x, y] = px(p);
      svg << x << ',' << y << ' ';
    }
    svg << "'/>\n";
    if (!a.trajectory.empty()) {
      const auto [x, y] = px(a.trajectory.back());
      svg << "<circle cx='" << x << "' cy='" << y << "' r='3' fill='" << colour << "'/>\n";
    }
  }
  svg << "<circle cx='" << kCentre << "' cy='" << kCentre << "' r='6' fill='black'/>\n"
      << "<line x1='" << kCentre << "' y1='" << kCentre << "' x2='" << kCentre << "' y2='"
      << kCentre - 30 << "' stroke='black' stroke-width='2'/>\n"
      << "<text x='10' y='" << kSize + 15
      << "'>person (black, facing up); blue: predicted comfort radius (tau = " << report.tau
      << "); green: halts at the comfort distance; orange: stopped by the virtual user</text>\n"
      << "</svg>\n";
  return svg.str();
}

}  // namespace proxbase::hil_sim
