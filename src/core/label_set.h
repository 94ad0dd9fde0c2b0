#pragma once
/// @file The label set of a scene or a model: its semantic classes plus free space, last.

#include <string>
#include <vector>

namespace semfuse::core {

/// K = classes.size() + 1 labels: the semantic classes in order, then free space (label K − 1).
/// Every volume, network and metric in semfuse indexes labels this way (docs/method.md §2).
/// Real data without semantics uses the single class "occupied" (K = 2).
struct LabelSet {
  std::vector<std::string> classes;  ///< free space excluded

  /// The label set of depth without semantics: {"occupied"}, K = 2.
  static LabelSet geometry() { return {{"occupied"}}; }
  bool isGeometry() const { return *this == geometry(); }

  int numLabels() const { return static_cast<int>(classes.size()) + 1; }
  int freeLabel() const { return static_cast<int>(classes.size()); }
  /// The class name of `label`, "free" for the free label.
  std::string name(int label) const;

  bool operator==(const LabelSet& other) const { return classes == other.classes; }
  bool operator!=(const LabelSet& other) const { return !(*this == other); }
  /// How this set differs from `other` ("K = 2 labels against K = 12", "class 3 is 'window'
  /// against 'door'"), or empty when they are equal; callers turn it into their own error.
  std::string mismatch(const LabelSet& other) const;
};

}  // namespace semfuse::core
