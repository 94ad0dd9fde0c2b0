#include "core/class_map.h"

#include <fnmatch.h>

#include <set>
#include <stdexcept>

namespace semfuse::core {

namespace {

int classIndex(const std::vector<std::string>& classes, const std::string& name) {
  for (size_t i = 0; i < classes.size(); ++i)
    if (classes[i] == name) return int(i);
  return -1;
}

std::string listClasses(const std::vector<std::string>& classes) {
  std::string s;
  for (const auto& c : classes) s += (s.empty() ? "" : ", ") + c;
  return s;
}

}  // namespace

void ClassMap::validate() const {
  if (classes.empty()) throw std::invalid_argument("the class map has no classes");
  std::set<std::string> seen;
  for (const auto& c : classes) {
    if (c.empty()) throw std::invalid_argument("the class map has an empty class name");
    if (c == "free") throw std::invalid_argument("'free' is not a class: free space is implicit");
    if (!seen.insert(c).second) throw std::invalid_argument("class '" + c + "' is listed twice");
  }
  for (const ClassRule& r : rules) {
    if (r.pattern.empty()) throw std::invalid_argument("a rule has an empty pattern");
    if (classIndex(classes, r.class_name) < 0)
      throw std::invalid_argument("rule '" + r.pattern + "' names class '" + r.class_name +
                                  "', which is not one of: " + listClasses(classes));
  }
  if (!default_class.empty() && classIndex(classes, default_class) < 0)
    throw std::invalid_argument("the default class '" + default_class +
                                "' is not one of: " + listClasses(classes));
}

std::vector<int> ClassMap::classify(const std::vector<std::string>& names) const {
  validate();
  std::vector<int> out;
  std::string unmatched;
  int n_unmatched = 0;
  for (const std::string& name : names) {
    int cls = -1;
    for (const ClassRule& r : rules) {
      if (fnmatch(r.pattern.c_str(), name.c_str(), FNM_CASEFOLD) == 0) {
        cls = classIndex(classes, r.class_name);
        break;
      }
    }
    if (cls < 0 && !default_class.empty()) cls = classIndex(classes, default_class);
    if (cls < 0) {
      if (n_unmatched++ < 10) unmatched += (unmatched.empty() ? "'" : ", '") + name + "'";
    }
    out.push_back(cls);
  }
  if (n_unmatched > 0)
    throw std::invalid_argument(
        "no rule matches " + std::to_string(n_unmatched) + " object(s): " + unmatched +
        (n_unmatched > 10 ? ", ..." : "") + " (add rules or a \"default\" class)");
  return out;
}

}  // namespace semfuse::core
