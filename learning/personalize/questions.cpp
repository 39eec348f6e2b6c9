#include "proxbase/personalize/questions.hpp"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>
#include <stdexcept>

namespace proxbase::personalize {

std::vector<DialogueItem> load_question_set(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read question set " + path.string());
  const auto j = nlohmann::json::parse(in);
  std::vector<DialogueItem> out;
  int index = 0;
  for (const auto& q : j.at("questions")) {
    DialogueItem d;
    const std::string where = path.string() + " item " + std::to_string(index++);
    d.object = q.value("object", "");
    d.question = q.value("question", "");
    const auto& a = q.at("answers");
    const auto& r = q.at("replies");
    if (a.size() != 2 || r.size() != 2)
      throw std::runtime_error(where + ": needs exactly two answers and two replies");
    for (int i = 0; i < 2; ++i) {
      d.answers[static_cast<std::size_t>(i)] = a[static_cast<std::size_t>(i)].get<std::string>();
      d.replies[static_cast<std::size_t>(i)] = r[static_cast<std::size_t>(i)].get<std::string>();
    }
    if (d.object.empty() || d.question.empty() || d.answers[0].empty() || d.answers[1].empty() ||
        d.replies[0].empty() || d.replies[1].empty())
      throw std::runtime_error(where + ": empty field");
    out.push_back(std::move(d));
  }
  if (out.empty()) throw std::runtime_error(path.string() + ": no questions");
  return out;
}

DialoguePicker::DialoguePicker(std::vector<DialogueItem> items, std::uint64_t seed)
    : items_(std::move(items)), seed_(seed) {
  if (items_.empty()) throw std::invalid_argument("DialoguePicker: no items");
}

const DialogueItem& DialoguePicker::peek() {
  if (cursor_ == order_.size()) {
    order_.resize(items_.size());
    std::iota(order_.begin(), order_.end(), std::size_t{0});
    std::mt19937_64 rng(seed_ + static_cast<std::uint64_t>(round_++));
    std::shuffle(order_.begin(), order_.end(), rng);
    cursor_ = 0;
  }
  return items_[order_[cursor_]];
}

const DialogueItem& DialoguePicker::next() {
  const DialogueItem& item = peek();
  ++cursor_;
  return item;
}

}  // namespace proxbase::personalize
