// A deterministic sequence of catalogue changes, shared by the helper process (which performs them) and the
// tests (which check what a database holds after N committed changes). Change k (1-based) depends only on k
// and on the state after changes 1..k-1, so "the database is at catalogue version N" fully determines what it
// must contain: N committed changes, nothing of change N+1.
#pragma once

#include "model_db_test_support.hpp"

#include <map>
#include <utility>

namespace objrec::test {

class ChangePlan {
 public:
  enum class Kind { Add, Replace, Reindex, RemoveView, RemoveObject };
  struct Change {
    Kind kind = Kind::Add;
    std::string object;
    std::string view;
    std::uint64_t seed = 0;  // data seed of the added/replaced view or of the new descriptors
    std::size_t points = 0;
  };
  /// What a stored view must be: regenerated from its seeds by `expected()`.
  struct Entry {
    std::uint64_t points_seed = 0;
    std::uint64_t descriptor_seed = 0;
    std::size_t points = 0;
  };
  using Key = std::pair<std::string, std::string>;  // (object, view): the order of loadAllViews()

  ChangePlan(std::size_t min_points, std::size_t max_points) : min_points_(min_points), max_points_(max_points) {}

  /// Change number `next_version()`, given the current state.
  Change next() const {
    const std::uint64_t k = version_ + 1;
    Change c;
    c.seed = k;
    Rng rng(k);
    c.points = min_points_ + static_cast<std::size_t>(rng.next() % (max_points_ - min_points_ + 1));
    const std::uint64_t pick = rng.next();
    if (k % 50 == 0 && state_.size() > 6) {
      c.kind = Kind::RemoveObject;
      c.object = std::next(state_.begin(), static_cast<long>(pick % state_.size()))->first.first;
      return c;
    }
    const int slot = static_cast<int>(k % 6);
    if (state_.size() < 3 || slot == 1 || slot == 2 || slot == 4) {
      c.kind = Kind::Add;
      c.object = "object_" + std::to_string(k % 3);
      c.view = "view_" + std::to_string(1000000 + k);
      return c;
    }
    const auto& key = std::next(state_.begin(), static_cast<long>(pick % state_.size()))->first;
    c.object = key.first;
    c.view = key.second;
    c.kind = slot == 3 ? Kind::Reindex : slot == 5 ? Kind::Replace : Kind::RemoveView;
    return c;
  }

  /// Applies `c` to the expected state (after it was committed).
  void apply(const Change& c) {
    const Key key{c.object, c.view};
    switch (c.kind) {
      case Kind::Add:
      case Kind::Replace: state_[key] = Entry{c.seed, c.seed, c.points}; break;
      case Kind::Reindex: state_.at(key).descriptor_seed = c.seed; break;
      case Kind::RemoveView: state_.erase(key); break;
      case Kind::RemoveObject:
        for (auto it = state_.begin(); it != state_.end();) it = it->first.first == c.object ? state_.erase(it) : std::next(it);
        break;
    }
    ++version_;
  }

  /// Advances the state to catalogue version `version` (>= the current one).
  void advanceTo(std::uint64_t version) {
    while (version_ < version) apply(next());
  }

  /// Performs `c` on `db` (one transaction, as every ModelDatabase change). `before_write` is called once the
  /// data is generated, right before the ModelDatabase call that makes the change.
  template <typename F>
  static void perform(ModelDatabase& db, const Change& c, F&& before_write) {
    switch (c.kind) {
      case Kind::Add:
      case Kind::Replace: {
        const ModelViewData view = viewFor(c.object, c.view, Entry{c.seed, c.seed, c.points});
        before_write();
        db.addView(view, c.kind == Kind::Replace ? IfViewExists::Replace : IfViewExists::Fail);
        break;
      }
      case Kind::Reindex: {
        const auto id = findViewId(db, c.object, c.view);
        ModelViewData d = db.getView(id);
        fillDescriptors(d, c.seed);
        before_write();
        db.replaceDescriptors(id, d.fpfh, d.global_descriptor);
        break;
      }
      case Kind::RemoveView: before_write(); db.removeView(c.object, c.view); break;
      case Kind::RemoveObject: before_write(); db.removeObject(c.object); break;
    }
  }

  static ModelViewData viewFor(const std::string& object, const std::string& view, const Entry& e) {
    ModelViewData d = makeView(object, view, e.points_seed, e.points);
    if (e.descriptor_seed != e.points_seed) fillDescriptors(d, e.descriptor_seed);
    return d;
  }

  /// The views the database must hold, in loadAllViews() order.
  std::vector<ModelViewData> expected() const {
    std::vector<ModelViewData> views;
    for (const auto& [key, entry] : state_) views.push_back(viewFor(key.first, key.second, entry));
    return views;
  }

  std::uint64_t version() const { return version_; }
  std::size_t size() const { return state_.size(); }

 private:
  static std::int64_t findViewId(ModelDatabase& db, const std::string& object, const std::string& view) {
    for (const auto& info : db.listViews(object)) {
      if (info.name == view) return info.id;
    }
    throw std::runtime_error("plan: no view " + object + "/" + view);
  }

  std::size_t min_points_, max_points_;
  std::uint64_t version_ = 0;
  std::map<Key, Entry> state_;
};

/// Compares a database snapshot with the plan's expectation; "" when equal, else what differs.
inline std::string compareWithPlan(const std::vector<ModelViewData>& stored, const ChangePlan& plan) {
  const auto expected = plan.expected();
  if (stored.size() != expected.size()) {
    return "at version " + std::to_string(plan.version()) + ": " + std::to_string(stored.size()) +
           " views stored, expected " + std::to_string(expected.size());
  }
  for (std::size_t i = 0; i < stored.size(); ++i) {
    const std::string diff = differenceBetween(stored[i], expected[i]);
    if (!diff.empty()) {
      return "at version " + std::to_string(plan.version()) + ", view " + expected[i].object + "/" +
             expected[i].name + ": " + diff;
    }
  }
  return "";
}

}  // namespace objrec::test
