#include "core/label_set.h"

namespace semfuse::core {

std::string LabelSet::name(int label) const {
  return label == freeLabel() ? "free" : classes.at(static_cast<size_t>(label));
}

std::string LabelSet::mismatch(const LabelSet& other) const {
  if (numLabels() != other.numLabels())
    return "K = " + std::to_string(numLabels()) + " labels against K = " +
           std::to_string(other.numLabels());
  for (size_t i = 0; i < classes.size(); ++i)
    if (classes[i] != other.classes[i])
      return "class " + std::to_string(i) + " is '" + classes[i] + "' against '" +
             other.classes[i] + "'";
  return "";
}

}  // namespace semfuse::core
