#include "formats/yaml_reader.h"

#include <yaml-cpp/depthguard.h>

namespace wcs::formats {

std::string FormatNumber(double v) {
  if (std::isnan(v)) return ".nan";
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  std::string s(buf, r.ptr);
  // "1e-06" is a float in YAML 1.2 but a string to YAML 1.1 readers (PyYAML): write "1.0e-06".
  const std::size_t e = s.find('e');
  if (e != std::string::npos && s.find('.') == std::string::npos) s.insert(e, ".0");
  return s;
}

std::string Short(double v) {
  std::ostringstream os;
  os << std::setprecision(6) << v;
  return os.str();
}

std::string OneLine(const std::string& s, std::size_t max_len) {
  std::string out;
  for (char c : s) {
    if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (c == '\t') out += "\\t";
    else out += c;
  }
  if (out.size() > max_len) out = out.substr(0, max_len) + "...";
  return out;
}

std::string JoinList(const std::vector<std::string>& items) {
  std::string s;
  for (std::size_t i = 0; i < items.size(); ++i) s += (i ? ", " : "") + items[i];
  return s;
}

std::string Join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string Index(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

std::string Size(Eigen::Index r, Eigen::Index c) {
  return std::to_string(r) + "x" + std::to_string(c);
}

std::string Describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Null: return "nothing (an empty value)";
    case YAML::NodeType::Scalar:
      if (n.Tag() == "!") return "the quoted string '" + OneLine(n.Scalar(), 40) + "'";
      return "'" + OneLine(n.Scalar(), 40) + "'";
    case YAML::NodeType::Sequence:
      return n.size() == 0 ? "an empty list" : "a list of " + std::to_string(n.size()) + " entries";
    case YAML::NodeType::Map: {
      if (n.size() == 0) return "an empty map";
      std::vector<std::string> keys;
      for (auto it = n.begin(); it != n.end() && keys.size() < 4; ++it)
        keys.push_back(it->first.IsScalar() ? OneLine(it->first.Scalar(), 20) : "?");
      return "a map with keys " + JoinList(keys) + (n.size() > 4 ? ", ..." : "");
    }
    case YAML::NodeType::Undefined: return "nothing";
  }
  return "?";
}

bool IsDecimalNumber(const std::string& s) {
  std::size_t i = 0, n = s.size();
  if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
  std::size_t digits = 0;
  while (i < n && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++digits;
  if (i < n && s[i] == '.') {
    ++i;
    while (i < n && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < n && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t exp_digits = 0;
    while (i < n && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++exp_digits;
    if (exp_digits == 0) return false;
  }
  return i == n;
}

bool IsNonFiniteLiteral(const std::string& s) {
  static const char* kLiterals[] = {".inf", "+.inf", "-.inf", ".Inf", "+.Inf", "-.Inf", ".INF",
                                    "+.INF", "-.INF", ".nan", ".NaN", ".NAN", "inf", "-inf",
                                    "nan", "infinity", "-infinity"};
  for (const char* l : kLiterals)
    if (s == l) return true;
  return false;
}

std::string YamlProblem(const YAML::ParserException& e) {
  if (dynamic_cast<const YAML::DeepRecursion*>(&e) != nullptr)
    return "expected lists and maps nested less deeply, got nesting beyond the YAML reader's limit "
           "(recursion depth 2000, a few hundred levels)";
  return "invalid YAML: " + e.msg;
}

bool IsRuleKey(const std::string& k) { return k == "linspace" || k == "logspace" || k == "list"; }

bool IsRuleMap(const YAML::Node& n) {
  if (!n.IsMap()) return false;
  for (auto it = n.begin(); it != n.end(); ++it)
    if (it->first.IsScalar() && IsRuleKey(it->first.Scalar())) return true;
  return false;
}

}  // namespace wcs::formats
