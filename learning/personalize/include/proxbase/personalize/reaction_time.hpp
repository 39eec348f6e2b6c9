// A person's reaction time, from the companion's reaction-time task (docs/personalization.md,
// "The label"): how long after the robot reaches the distance they want a person's Stop is
// pressed. The label of a trial is press distance + speed x this time.
//
// The task shows a large target after a random wait; the person taps it. A tap's reaction time
// is measured on the tablet (the page's monotonic clock, so no link latency is in it). From the
// taps of one test:
//   1. a tap before kMinPlausibleReactionS is an anticipation, one after kMaxPlausibleReactionS
//      a lapse (looked away): both dropped;
//   2. of the rest, a tap more than kOutlierMads scaled MADs from their median is dropped;
//   3. with at least kMinKeptTaps left, the person's reaction time is their median; otherwise
//      the test is not valid (ask again) and the prior stands.
// Until a person has a valid test, kReactionTimePriorS is used.
#pragma once

#include <optional>
#include <vector>

namespace proxbase::personalize {

// s. A population prior for older adults pressing a button when an approaching robot reaches a
// distance: simple visual reaction time rises from ~0.3 s (young adults) to ~0.4-0.5 s past 65,
// and stopping a moving object adds a decision; the simulated population's reaction means
// span 0.15-0.9 s. 0.5 s is the middle of what an older adult's press takes.
inline constexpr double kReactionTimePriorS = 0.5;
inline constexpr double kMinPlausibleReactionS = 0.15;
inline constexpr double kMaxPlausibleReactionS = 2.0;
inline constexpr double kOutlierMads = 3.0;
inline constexpr int kMinKeptTaps = 3;
inline constexpr int kReactionTaps = 5;  // the companion's task asks for this many

struct ReactionSummary {
  std::vector<bool> kept;                 // one per tap
  std::optional<double> reaction_time_s;  // empty: not valid (too few kept taps)
  int anticipations = 0, lapses = 0, outliers = 0;
};

// Non-finite taps count as lapses.
ReactionSummary summarise_reaction_taps(const std::vector<double>& taps_s);

// The time the labels use: the latest valid test's, else the prior.
double reaction_time_or_prior(const std::optional<double>& measured_s) noexcept;

}  // namespace proxbase::personalize
