#include "proxbase/personalize/questions.hpp"

#include <gtest/gtest.h>

#include <set>

namespace pp = proxbase::personalize;

TEST(Questions, project_set_has_at_least_40_distinct_objects_in_the_studys_form) {
  const auto items = pp::load_question_set(PROXBASE_SOURCE_DIR "/data/questions.json");
  std::set<std::string> objects;
  for (const auto& q : items) objects.insert(q.object);
  EXPECT_GE(objects.size(), 40u);
  EXPECT_EQ(objects.size(), items.size());
}

TEST(Questions, picker_repeats_nothing_until_the_set_is_used_up) {
  auto items = pp::load_question_set(PROXBASE_SOURCE_DIR "/data/questions.json");
  pp::DialoguePicker picker(items, 3);
  std::set<std::string> seen;
  for (std::size_t i = 0; i < items.size(); ++i) seen.insert(picker.next().object);
  EXPECT_EQ(seen.size(), items.size());
}

TEST(DialoguePicker, peek_shows_what_next_takes_and_leaves_the_sequence_as_it_was) {
  const auto items = proxbase::personalize::load_question_set(PROXBASE_SOURCE_DIR "/data/questions.json");
  proxbase::personalize::DialoguePicker taking(items, 7), peeking(items, 7);
  for (std::size_t i = 0; i < 2 * items.size() + 3; ++i) {  // across two reshuffles
    const std::string shown = peeking.peek().object;
    EXPECT_EQ(peeking.peek().object, shown) << "peek took the item";
    EXPECT_EQ(peeking.next().object, shown) << i;
    EXPECT_EQ(taking.next().object, shown) << "peeking changed the order at " << i;
  }
}
