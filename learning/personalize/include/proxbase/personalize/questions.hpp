// The dialogue after each stop (docs/design.md §6): data/questions.json, the study's form (object,
// question, two answers, two replies). The session publishes one per trial for a tablet/speaker.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace proxbase::personalize {

struct DialogueItem {
  std::string object;
  std::string question;
  std::array<std::string, 2> answers;
  std::array<std::string, 2> replies;  // replies[i] follows answers[i]
};

// Throws std::runtime_error naming the item when a field is missing or empty.
std::vector<DialogueItem> load_question_set(const std::filesystem::path& path);

// Deterministic order without repeats until the set is exhausted (shuffled per seed).
class DialoguePicker {
 public:
  DialoguePicker(std::vector<DialogueItem> items, std::uint64_t seed);
  const DialogueItem& next();
  // The item next() will return, without taking it (the object the robot fetches before the
  // approach it asks about afterwards); the sequence next() gives is the same either way.
  const DialogueItem& peek();

 private:
  std::vector<DialogueItem> items_;
  std::vector<std::size_t> order_;
  std::size_t cursor_ = 0;
  std::uint64_t seed_;
  int round_ = 0;
};

}  // namespace proxbase::personalize
