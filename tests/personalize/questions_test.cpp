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
