#include <punctual/app/YamlKeys.hpp>

#include <map>

namespace punctual {

namespace {

std::optional<DuplicateKey> walk(const YAML::Node& node, const std::string& path) {
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      if (auto d = walk(node[i], path + "[" + std::to_string(i) + "]")) return d;
    }
  } else if (node.IsMap()) {
    std::map<std::string, int> lines;  // key -> 1-based line of its first occurrence
    for (const auto& kv : node) {
      if (!kv.first.IsScalar()) continue;  // a complex key: the field checks refuse it
      const std::string key = kv.first.Scalar();
      const std::string here = path.empty() ? key : path + "." + key;
      const int line = kv.first.Mark().line + 1;
      auto [it, fresh] = lines.emplace(key, line);
      if (!fresh) return DuplicateKey{here, it->second, line};
      if (auto d = walk(kv.second, here)) return d;
    }
  }
  return std::nullopt;
}

}  // namespace

std::string DuplicateKey::message() const {
  return path + ": duplicate key at lines " + std::to_string(first_line) + " and " +
         std::to_string(second_line) + " (give each key once; the first would win)";
}

std::optional<DuplicateKey> find_duplicate_key(const YAML::Node& root) {
  return walk(root, "");
}

}  // namespace punctual
