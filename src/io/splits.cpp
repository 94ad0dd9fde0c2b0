#include "io/splits.h"

#include "core/atomic_file.h"
#include "core/error.h"

#include <nlohmann/json.hpp>

#include <fstream>

namespace semfuse::io {

core::SceneSplits readSplits(const std::string& data_dir) {
  const std::string path = data_dir + "/splits.json";
  std::ifstream in(path);
  if (!in) throw core::IoError(path, "cannot open (is --data a `semfuse simulate` output?)");
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    core::SceneSplits s;
    s.train = j.at("train").get<std::vector<std::string>>();
    s.val = j.at("val").get<std::vector<std::string>>();
    s.test = j.at("test").get<std::vector<std::string>>();
    s.seed = j.value("seed", uint64_t{0});
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw core::IoError(path, std::string("invalid splits file: ") + e.what());
  }
}

void writeSplits(const std::string& data_dir, const core::SceneSplits& s) {
  // Key order as nlohmann::json sorts it: seed, test, train, val.
  const nlohmann::json j = {{"train", s.train}, {"val", s.val}, {"test", s.test}, {"seed", s.seed}};
  core::writeTextFile(data_dir + "/splits.json", j.dump(2) + "\n");
}

}  // namespace semfuse::io
