// Grouped cross-validation folds (10-fold CV grouped by scenario identifier).
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "proxbase/learn/evaluate.hpp"

namespace pl = proxbase::learn;

namespace {

std::vector<std::string> ids_with_repeats(int scenarios, int copies) {
  std::vector<std::string> ids;
  for (int c = 0; c < copies; ++c) {
    for (int s = 0; s < scenarios; ++s) ids.push_back("scene-" + std::to_string(s * 7 % scenarios));
  }
  return ids;
}

TEST(GroupFolds, every_identifier_gets_exactly_one_fold_in_range) {
  const auto ids = ids_with_repeats(743, 2);
  const auto folds = pl::group_folds(ids, 10, 1);
  EXPECT_EQ(folds.size(), 743u);
  for (const auto& id : ids) {
    ASSERT_EQ(folds.count(id), 1u) << id;
    EXPECT_GE(folds.at(id), 0);
    EXPECT_LT(folds.at(id), 10);
  }
}

TEST(GroupFolds, fold_sizes_differ_by_at_most_one_identifier) {
  const auto folds = pl::group_folds(ids_with_repeats(743, 3), 10, 5);
  std::map<int, int> size;
  for (const auto& [id, f] : folds) ++size[f];
  ASSERT_EQ(size.size(), 10u);
  int lo = 1 << 30, hi = 0;
  for (const auto& [f, n] : size) {
    lo = std::min(lo, n);
    hi = std::max(hi, n);
  }
  EXPECT_LE(hi - lo, 1);
}

TEST(GroupFolds, is_deterministic_in_the_seed_and_shuffles_with_it) {
  const auto ids = ids_with_repeats(200, 1);
  EXPECT_EQ(pl::group_folds(ids, 10, 3), pl::group_folds(ids, 10, 3));
  EXPECT_NE(pl::group_folds(ids, 10, 3), pl::group_folds(ids, 10, 4));
}

TEST(GroupFolds, does_not_depend_on_the_order_of_the_items) {
  auto ids = ids_with_repeats(100, 2);
  const auto a = pl::group_folds(ids, 10, 9);
  std::reverse(ids.begin(), ids.end());
  EXPECT_EQ(a, pl::group_folds(ids, 10, 9));
}

}  // namespace

TEST(Evaluate, unseen_scene_columns_are_the_items_whose_scene_no_training_item_shares) {
  proxbase::learn::SocNavDataset ds;
  for (const char* id : {"00001 A", "00002 A", "00002 A"}) {  // a scene and its mirror share an id
    proxbase::learn::SocNavItem item;
    item.identifier = id;
    ds.train.push_back(item);
  }
  proxbase::learn::Examples ex;
  ex.identifiers = {"00001 A", "00003 B", "00002 A", "00004 A"};
  ex.y = Eigen::VectorXd::Zero(4);
  ex.x = Eigen::MatrixXd::Zero(proxbase::proxemics::kFeatureCount, 4);
  EXPECT_EQ(proxbase::learn::unseen_scene_columns(ex, ds), (std::vector<int>{1, 3}));
}
