#include "proxbase/hil_sim/study_chart.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace pp = proxbase::personalize;

namespace {

// A hand-made result: person i has MAE general 20 + i, FT-ATL 8 + i, FT-RS 6 + 2i and comfort
// errors 30 + i, 10 + i, 4 + i cm.
proxbase::hil_sim::StudyResult made_up_result(int people) {
  proxbase::hil_sim::StudyResult r;
  r.options.people = people;
  r.options.seed = 7;
  for (int i = 0; i < people; ++i) {
    proxbase::hil_sim::PersonResult p;
    p.profile.id = 100 + i;
    p.general.mae = 20 + i;
    p.atl.mae = 8 + i;
    p.rs.mae = 6 + 2 * i;
    p.general.comfort_cm = 30 + i;
    p.atl.comfort_cm = 10 + i;
    p.rs.comfort_cm = 4 + i;
    r.people.push_back(p);
  }
  return r;
}

struct Element {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::vector<std::string> ancestors_ids;  // ids of enclosing elements that have one
};

// Minimal well-formedness check (every start tag closed in order, attributes quoted, one root
// <svg>) that also collects the elements with their attributes.
std::vector<Element> parse_elements(const std::string& doc, std::string& error) {
  std::vector<Element> out;
  std::vector<Element> stack;
  const std::regex attribute(R"re(([A-Za-z_:][-A-Za-z0-9_:.]*)="([^"<]*)")re");
  std::size_t pos = 0;
  int roots = 0;
  while ((pos = doc.find('<', pos)) != std::string::npos) {
    const auto end = doc.find('>', pos);
    if (end == std::string::npos) {
      error = "unterminated tag";
      return out;
    }
    std::string tag = doc.substr(pos + 1, end - pos - 1);
    pos = end + 1;
    if (tag.starts_with("?")) continue;  // XML declaration
    if (tag.starts_with("/")) {
      if (stack.empty() || stack.back().name != tag.substr(1)) {
        error = "mismatched </" + tag.substr(1) + ">";
        return out;
      }
      stack.pop_back();
      continue;
    }
    const bool self_closing = tag.ends_with("/");
    if (self_closing) tag.pop_back();
    Element e;
    const auto space = tag.find_first_of(" \n");
    e.name = tag.substr(0, space);
    const std::string attrs = space == std::string::npos ? "" : tag.substr(space);
    std::string rest = std::regex_replace(attrs, attribute, "");
    if (rest.find_first_not_of(" \n") != std::string::npos) {
      error = "malformed attributes in <" + e.name + ">: " + rest;
      return out;
    }
    for (std::sregex_iterator it(attrs.begin(), attrs.end(), attribute), stop; it != stop; ++it)
      e.attributes[(*it)[1]] = (*it)[2];
    for (const auto& a : stack)
      if (a.attributes.count("id")) e.ancestors_ids.push_back(a.attributes.at("id"));
    if (stack.empty()) ++roots;
    out.push_back(e);
    if (!self_closing) stack.push_back(e);
  }
  if (!stack.empty()) error = "<" + stack.back().name + "> not closed";
  if (roots != 1) error = "expected one root element";
  return out;
}

}  // namespace

TEST(StudyChart, is_well_formed_svg_with_one_bar_group_per_person_in_each_panel) {
  const auto svg = proxbase::hil_sim::study_chart_svg(made_up_result(5));
  std::string error;
  const auto elements = parse_elements(svg, error);
  ASSERT_TRUE(error.empty()) << error;
  ASSERT_FALSE(elements.empty());
  EXPECT_EQ(elements.front().name, "svg");
  EXPECT_EQ(elements.front().attributes.at("xmlns"), "http://www.w3.org/2000/svg");
  std::map<std::string, int> groups_per_panel;
  std::map<std::string, std::map<std::string, int>> bars_per_person;  // panel -> person -> bars
  std::string person;
  for (const auto& e : elements) {
    if (e.name == "g" && e.attributes.count("class") && e.attributes.at("class") == "person") {
      ASSERT_EQ(e.ancestors_ids.size(), 1u);
      ++groups_per_panel[e.ancestors_ids.front()];
      person = e.attributes.at("data-person");
    }
    if (e.name == "rect" && e.attributes.count("class") && e.attributes.at("class") == "bar")
      ++bars_per_person[e.ancestors_ids.front()][person];
  }
  EXPECT_EQ(groups_per_panel, (std::map<std::string, int>{{"mae", 5}, {"comfort_cm", 5}}));
  for (const auto& [panel, people] : bars_per_person) {
    EXPECT_EQ(people.size(), 5u) << panel;
    for (const auto& [id, bars] : people) EXPECT_EQ(bars, 3) << panel << " person " << id;
  }
  for (const char* text : {"general model", "FT-ATL", "FT-RS", "person", "MAE", "(cm)"})
    EXPECT_NE(svg.find(text), std::string::npos) << text;
}

TEST(StudyChart, bar_heights_are_proportional_to_the_values_from_a_common_baseline) {
  const auto result = made_up_result(6);
  std::string error;
  const auto elements = parse_elements(proxbase::hil_sim::study_chart_svg(result), error);
  ASSERT_TRUE(error.empty()) << error;
  std::map<std::string, double> baseline, axis_max;
  std::map<std::string, std::vector<std::pair<double, double>>> bars;  // panel -> (value, h)
  for (const auto& e : elements) {
    if (e.name == "g" && e.attributes.count("class") && e.attributes.at("class") == "panel") {
      baseline[e.attributes.at("id")] = std::stod(e.attributes.at("data-baseline"));
      axis_max[e.attributes.at("id")] = std::stod(e.attributes.at("data-axis-max"));
    }
    if (e.name == "rect" && e.attributes.count("class") && e.attributes.at("class") == "bar") {
      const auto& panel = e.ancestors_ids.front();
      const double y = std::stod(e.attributes.at("y")), h = std::stod(e.attributes.at("height"));
      EXPECT_NEAR(y + h, baseline.at(panel), 1e-3) << "bars stand on the panel's baseline";
      bars[panel].push_back({std::stod(e.attributes.at("data-value")), h});
    }
  }
  ASSERT_EQ(bars.size(), 2u);
  // The values in the chart are the result's, in person order general / ATL / RS.
  std::vector<double> mae_values;
  for (const auto& p : result.people)
    for (double v : {p.general.mae, p.atl.mae, p.rs.mae}) mae_values.push_back(v);
  ASSERT_EQ(bars.at("mae").size(), mae_values.size());
  for (std::size_t i = 0; i < mae_values.size(); ++i)
    EXPECT_NEAR(bars.at("mae")[i].first, mae_values[i], 1e-3);
  for (const auto& [panel, list] : bars) {
    const double px_per_unit = list.front().second / list.front().first;
    double largest = 0;
    for (const auto& [value, h] : list) {
      EXPECT_NEAR(h, value * px_per_unit, 1e-2) << panel << " value " << value;
      largest = std::max(largest, value);
    }
    EXPECT_GE(axis_max.at(panel), largest) << panel << ": the axis covers every bar";
    EXPECT_LE(axis_max.at(panel), 2.5 * largest) << panel << ": and is not needlessly tall";
  }
  // Person 5's FT-RS MAE (6 + 2 * 5 = 16) is twice person 1's (6 + 2 = 8): twice as high a bar.
  EXPECT_NEAR(bars.at("mae")[5 * 3 + 2].second, 2.0 * bars.at("mae")[1 * 3 + 2].second, 1e-2);
}

TEST(StudyChart, write_study_chart_creates_the_svg_file_in_the_report_dir) {
  const auto dir = std::filesystem::temp_directory_path() / "proxbase_study_chart_test";
  std::filesystem::remove_all(dir);
  proxbase::hil_sim::write_study_chart(made_up_result(3), dir);
  std::ifstream in(dir / proxbase::hil_sim::kStudyChartFile);
  ASSERT_TRUE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), proxbase::hil_sim::study_chart_svg(made_up_result(3)));
  std::filesystem::remove_all(dir);
}

TEST(StudyChart, a_missing_comfort_distance_draws_an_empty_bar_not_a_broken_document) {
  auto result = made_up_result(2);
  result.people[1].rs.comfort_cm = std::nan("");
  std::string error;
  const auto elements = parse_elements(proxbase::hil_sim::study_chart_svg(result), error);
  ASSERT_TRUE(error.empty()) << error;
  int empty = 0;
  for (const auto& e : elements)
    if (e.name == "rect" && e.attributes.count("data-value") &&
        e.attributes.at("data-value") == "NaN") {
      EXPECT_EQ(std::stod(e.attributes.at("height")), 0.0);
      ++empty;
    }
  EXPECT_EQ(empty, 1);
}

TEST(BearingSpreadChart, one_point_per_person_and_condition_placed_linearly_from_the_origin) {
  auto result = made_up_result(4);
  for (int i = 0; i < 4; ++i) {
    result.people[static_cast<std::size_t>(i)].atl.bearing_sd_deg = 10 + i;   // ATL: narrow
    result.people[static_cast<std::size_t>(i)].rs.bearing_sd_deg = 40 + 5 * i;  // RS: wide
  }
  std::string error;
  const auto elements =
      parse_elements(proxbase::hil_sim::bearing_spread_chart_svg(result), error);
  ASSERT_TRUE(error.empty()) << error;
  std::map<std::string, std::string> plot;
  std::map<std::string, int> per_condition;
  std::vector<Element> points;
  for (const auto& e : elements) {
    if (e.name == "g" && e.attributes.count("class") && e.attributes.at("class") == "plot")
      plot = e.attributes;
    if (e.name == "circle" && e.attributes.count("class") && e.attributes.at("class") == "point") {
      ++per_condition[e.attributes.at("data-condition")];
      points.push_back(e);
    }
  }
  EXPECT_EQ(per_condition["ft_atl"], 4);
  EXPECT_EQ(per_condition["ft_rs"], 4);
  ASSERT_FALSE(plot.empty());
  const double ax = std::stod(plot.at("data-axis-max-x")), ay = std::stod(plot.at("data-axis-max-y"));
  const double ox = std::stod(plot.at("data-origin-x")), oy = std::stod(plot.at("data-origin-y"));
  const double w = std::stod(plot.at("data-width")), h = std::stod(plot.at("data-height"));
  EXPECT_GE(ax, 55.0);  // the widest RS spread fits
  EXPECT_GE(ay, 12.0);  // the largest FT MAE (RS, 6 + 2 * 3) fits
  for (const auto& p : points) {
    const double x = std::stod(p.attributes.at("data-x")), y = std::stod(p.attributes.at("data-y"));
    EXPECT_NEAR(std::stod(p.attributes.at("cx")), ox + x / ax * w, 1e-3);
    EXPECT_NEAR(std::stod(p.attributes.at("cy")), oy - y / ay * h, 1e-3);
  }
}

TEST(BearingSpreadChart, is_written_beside_the_study_chart) {
  const auto dir = std::filesystem::temp_directory_path() / "proxbase_spread_chart_test";
  std::filesystem::remove_all(dir);
  proxbase::hil_sim::write_bearing_spread_chart(made_up_result(2), dir);
  std::ifstream in(dir / proxbase::hil_sim::kBearingSpreadChartFile);
  ASSERT_TRUE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(), proxbase::hil_sim::bearing_spread_chart_svg(made_up_result(2)));
  std::filesystem::remove_all(dir);
}
