#pragma once
/// @file Classes of named objects by pattern (the `--labels MAP.json` of `simulate --mesh`,
/// docs/simulator.md): rules "glob pattern → class", the first matching rule wins.

#include <string>
#include <vector>

namespace semfuse::core {

struct ClassRule {
  std::string pattern;     ///< shell glob (*, ?, [...]), matched case-insensitively
  std::string class_name;  ///< one of ClassMap::classes
};

struct ClassMap {
  std::vector<std::string> classes;  ///< the label set's classes, free space excluded
  std::vector<ClassRule> rules;
  /// The class of names no rule matches; empty: such a name is an error.
  std::string default_class;

  /// Throws std::invalid_argument naming the problem: no or repeated classes, a rule or the
  /// default naming a class not in `classes`, an empty pattern.
  void validate() const;
  /// The class index of each name; throws std::invalid_argument listing every name that no
  /// rule matches when there is no default.
  std::vector<int> classify(const std::vector<std::string>& names) const;
};

}  // namespace semfuse::core
