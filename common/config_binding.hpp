#pragma once
// Binds plain configuration structs to YAML in both directions, with one description per struct:
//
//   template <class V> void describe(V& v, PlannerConfig& c) {
//     v.field("n", c.num_candidates);
//     v.field("p_fr", c.frontier_probability);
//   }
//
// ConfigReader applies a YAML mapping to a struct (keys that are absent keep their defaults) and
// rejects unknown keys and wrong types with the source name, the key path and the line;
// ConfigWriter emits the resolved struct, every field, so that a log holds the whole
// configuration. Range checks stay with each struct's own validate(). Header only; users link
// yaml-cpp.

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "common/result.hpp"

namespace semexp::config {

namespace detail {

inline std::string where(const std::string& source, const std::string& path, const YAML::Node& n) {
  std::ostringstream s;
  s << source;
  if (n.Mark().line >= 0) s << ":" << n.Mark().line + 1;
  s << ": " << (path.empty() ? "(top level)" : path);
  return s.str();
}

template <typename T>
bool read_scalar(const YAML::Node& n, T& out, std::string& why) {
  if (!n.IsScalar()) {
    why = "expected a scalar";
    return false;
  }
  const std::string text = n.Scalar();
  if constexpr (std::is_same_v<T, bool>) {
    if (text == "true" || text == "True" || text == "TRUE") return out = true, true;
    if (text == "false" || text == "False" || text == "FALSE") return out = false, true;
    why = "expected true or false, got '" + text + "'";
    return false;
  } else if constexpr (std::is_integral_v<T>) {
    try {
      size_t used = 0;
      if constexpr (std::is_signed_v<T>) {
        const long long v = std::stoll(text, &used, 10);
        if (used != text.size() || v < std::numeric_limits<T>::min() ||
            v > std::numeric_limits<T>::max())
          throw std::out_of_range("");
        out = static_cast<T>(v);
      } else {
        if (!text.empty() && text[0] == '-') throw std::out_of_range("");
        const unsigned long long v = std::stoull(text, &used, 10);
        if (used != text.size() || v > std::numeric_limits<T>::max()) throw std::out_of_range("");
        out = static_cast<T>(v);
      }
      return true;
    } catch (const std::exception&) {
      why = "expected an integer in [" + std::to_string(std::numeric_limits<T>::min()) + ", " +
            std::to_string(std::numeric_limits<T>::max()) + "], got '" + text + "'";
      return false;
    }
  } else if constexpr (std::is_floating_point_v<T>) {
    try {
      size_t used = 0;
      const double v = std::stod(text, &used);
      if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument("");
      if (!std::isfinite(static_cast<T>(v))) {  // 1e300 in a float: infinite
        why = "expected a number that fits a 32-bit float (magnitude at most 3.4e38), got '" +
              text + "'";
        return false;
      }
      out = static_cast<T>(v);
      return true;
    } catch (const std::exception&) {
      why = "expected a finite number, got '" + text + "'";
      return false;
    }
  } else if constexpr (std::is_same_v<T, std::string>) {
    out = text;
    return true;
  } else {
    static_assert(sizeof(T) == 0, "unsupported scalar type");
  }
}

}  // namespace detail

// Applies a YAML mapping to a struct. Collects the first error; later calls are no-ops.
class ConfigReader {
 public:
  ConfigReader(YAML::Node node, std::string source, std::string path = "")
      : node_(std::move(node)), source_(std::move(source)), path_(std::move(path)) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) {
      fail(node_, "expected a mapping of keys to values");
    }
  }

  template <typename T>
  void field(const char* key, T& value) {
    if (!status_.is_ok() || !node_ || node_.IsNull()) return;
    seen_.insert(key);
    const YAML::Node child = node_[key];
    if (!child) return;
    read_value(child, join(key), value);
  }

  // An enumeration spelt by name: names[i] is the spelling of values[i].
  template <typename E>
  void choice(const char* key, E& value, const std::vector<std::pair<std::string, E>>& names) {
    if (!status_.is_ok() || !node_ || node_.IsNull()) return;
    seen_.insert(key);
    const YAML::Node child = node_[key];
    if (!child) return;
    std::string text;
    std::string why;
    if (!detail::read_scalar(child, text, why)) return fail(child, why, join(key));
    std::string options;
    for (const auto& [name, v] : names) {
      if (name == text) {
        value = v;
        return;
      }
      options += (options.empty() ? "" : ", ") + name;
    }
    fail(child, "'" + text + "' is not one of " + options, join(key));
  }

  // A nested struct with its own describe().
  template <typename T>
  void section(const char* key, T& value) {
    if (!status_.is_ok() || !node_ || node_.IsNull()) return;
    seen_.insert(key);
    const YAML::Node child = node_[key];
    if (!child) return;
    ConfigReader sub(child, source_, join(key));
    describe(sub, value);
    Status s = sub.finish();
    if (!s.is_ok()) status_ = s;
  }

  // Unknown keys are errors: a misspelt key must never be silently ignored.
  // So are keys given twice: YAML forbids them, and the parser keeps the first silently.
  Status finish() {
    if (status_.is_ok() && node_ && node_.IsMap()) {
      std::set<std::string> given;
      for (const auto& kv : node_) {
        const std::string key = kv.first.as<std::string>();
        if (!given.insert(key).second) {
          fail(kv.first, "key '" + key + "' is given twice", join(key));
          break;
        }
        if (!seen_.count(key)) {
          std::string known;
          for (const auto& k : seen_) known += (known.empty() ? "" : ", ") + k;
          fail(kv.first, "unknown key '" + key + "' (known here: " + known + ")", join(key));
          break;
        }
      }
    }
    return status_;
  }

 private:
  std::string join(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  void fail(const YAML::Node& n, const std::string& why, const std::string& path = "") {
    if (!status_.is_ok()) return;
    status_ = Status(ErrorCode::kInvalidArgument,
                     detail::where(source_, path.empty() ? path_ : path, n) + ": " + why);
  }

  template <typename T>
  void read_value(const YAML::Node& n, const std::string& path, T& out) {
    std::string why;
    if constexpr (std::is_arithmetic_v<T> || std::is_same_v<T, std::string>) {
      T v{};
      if (!detail::read_scalar(n, v, why)) return fail(n, why, path);
      out = v;
    } else if constexpr (std::is_same_v<T, Eigen::Vector3f> || std::is_same_v<T, Eigen::Vector3d>) {
      if (!n.IsSequence() || n.size() != 3) return fail(n, "expected a list of 3 numbers", path);
      T v;
      for (int i = 0; i < 3; ++i) {
        typename T::Scalar c{};
        if (!detail::read_scalar(n[i], c, why)) return fail(n, why, path);
        v[i] = c;
      }
      out = v;
    } else if constexpr (std::is_same_v<T, Eigen::AlignedBox3f>) {
      if (!n.IsMap() || !n["min"] || !n["max"] || n.size() != 2)
        return fail(n, "expected {min: [x, y, z], max: [x, y, z]}", path);
      Eigen::Vector3f lo, hi;
      read_value(n["min"], path + ".min", lo);
      read_value(n["max"], path + ".max", hi);
      if (!status_.is_ok()) return;
      // An inverted box reads as empty, which means "no bounds" where bounds are optional: it
      // would silently stand for the default. The empty box itself is written as Eigen's
      // (min the largest float, max the lowest) and reads back as it.
      const bool empty = (lo.array() == std::numeric_limits<float>::max()).all() &&
                         (hi.array() == std::numeric_limits<float>::lowest()).all();
      if (!empty && (lo.array() > hi.array()).any()) {
        return fail(n, "min exceeds max on an axis", path);
      }
      out = Eigen::AlignedBox3f(lo, hi);
    } else if constexpr (is_vector<T>::value) {
      if (!n.IsSequence()) return fail(n, "expected a list", path);
      T v;
      for (size_t i = 0; i < n.size(); ++i) {
        typename T::value_type e{};
        read_value(n[i], path + "[" + std::to_string(i) + "]", e);
        if (!status_.is_ok()) return;
        v.push_back(std::move(e));
      }
      out = std::move(v);
    } else if constexpr (is_string_map<T>::value) {
      if (!n.IsMap()) return fail(n, "expected a mapping", path);
      T v;
      for (const auto& kv : n) {
        const std::string k = kv.first.as<std::string>();
        typename T::mapped_type e{};
        read_value(kv.second, path + "." + k, e);
        if (!status_.is_ok()) return;
        v[k] = std::move(e);
      }
      out = std::move(v);
    } else {
      static_assert(sizeof(T) == 0, "unsupported configuration field type");
    }
  }

  template <typename T>
  struct is_vector : std::false_type {};
  template <typename E, typename A>
  struct is_vector<std::vector<E, A>> : std::true_type {};
  template <typename T>
  struct is_string_map : std::false_type {};
  template <typename E>
  struct is_string_map<std::map<std::string, E>> : std::true_type {};

  YAML::Node node_;
  std::string source_;
  std::string path_;
  std::set<std::string> seen_;
  Status status_;
};

// Emits every field of a struct as YAML, numbers round-trippable.
class ConfigWriter {
 public:
  explicit ConfigWriter(YAML::Emitter& out) : out_(out) {}

  template <typename T>
  void field(const char* key, const T& value) {
    out_ << YAML::Key << key << YAML::Value;
    write_value(value);
  }

  template <typename E>
  void choice(const char* key, const E& value,
              const std::vector<std::pair<std::string, E>>& names) {
    for (const auto& [name, v] : names) {
      if (v == value) {
        out_ << YAML::Key << key << YAML::Value << name;
        return;
      }
    }
    out_ << YAML::Key << key << YAML::Value << "(unnamed)";
  }

  template <typename T>
  void section(const char* key, T& value) {
    out_ << YAML::Key << key << YAML::Value << YAML::BeginMap;
    describe(*this, value);
    out_ << YAML::EndMap;
  }

 private:
  template <typename T>
  void write_value(const T& v) {
    if constexpr (std::is_same_v<T, bool>) {
      out_ << (v ? "true" : "false");
    } else if constexpr (std::is_floating_point_v<T>) {
      std::ostringstream s;
      s.precision(std::numeric_limits<T>::max_digits10);
      s << v;
      out_ << s.str();
    } else if constexpr (std::is_integral_v<T>) {
      out_ << std::to_string(v);
    } else if constexpr (std::is_same_v<T, std::string>) {
      out_ << YAML::DoubleQuoted << v;
    } else if constexpr (std::is_same_v<T, Eigen::Vector3f> || std::is_same_v<T, Eigen::Vector3d>) {
      out_ << YAML::Flow << YAML::BeginSeq;
      for (int i = 0; i < 3; ++i) write_value(v[i]);
      out_ << YAML::EndSeq;
    } else if constexpr (std::is_same_v<T, Eigen::AlignedBox3f>) {
      out_ << YAML::BeginMap << YAML::Key << "min" << YAML::Value;
      write_value(Eigen::Vector3f(v.min()));
      out_ << YAML::Key << "max" << YAML::Value;
      write_value(Eigen::Vector3f(v.max()));
      out_ << YAML::EndMap;
    } else if constexpr (requires { v.begin()->first; }) {
      out_ << YAML::BeginMap;
      for (const auto& [k, e] : v) {
        out_ << YAML::Key << k << YAML::Value;
        write_value(e);
      }
      out_ << YAML::EndMap;
    } else {
      out_ << YAML::Flow << YAML::BeginSeq;
      for (const auto& e : v) write_value(e);
      out_ << YAML::EndSeq;
    }
  }

  YAML::Emitter& out_;
};

// The offset of the first byte that cannot be in a YAML text file: a control character other
// than tab, line feed and carriage return, or a byte outside a well-formed UTF-8 sequence.
// npos when there is none.
inline size_t first_non_text_byte(std::string_view s) {
  for (size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7F) return i;
      ++i;
      continue;
    }
    // Lead byte: the count of continuation bytes and the range of the first one.
    size_t n = 0;
    unsigned char lo = 0x80, hi = 0xBF;
    if (c >= 0xC2 && c <= 0xDF) {
      n = 1;
    } else if (c >= 0xE0 && c <= 0xEF) {
      n = 2;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      n = 3;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    } else {
      return i;
    }
    for (size_t k = 1; k <= n; ++k) {
      if (i + k >= s.size()) return i;
      const auto b = static_cast<unsigned char>(s[i + k]);
      if (b < (k == 1 ? lo : 0x80) || b > (k == 1 ? hi : 0xBF)) return i;
    }
    i += n + 1;
  }
  return std::string_view::npos;
}

// Parses YAML text into `value` (a struct with a describe()). `source` names the input in errors.
template <typename T>
Status load_yaml(const std::string& text, const std::string& source, T& value) {
  if (const size_t at = first_non_text_byte(text); at != std::string_view::npos) {
    const size_t line = size_t(std::count(text.begin(), text.begin() + std::ptrdiff_t(at), '\n'));
    return Status(ErrorCode::kInvalidArgument, source + ":" + std::to_string(line + 1) +
                                                   ": not a YAML text file (byte " +
                                                   std::to_string(at) + " is not UTF-8 text)");
  }
  YAML::Node root;
  try {
    // Empty documents (a trailing "---") hold nothing.
    std::vector<YAML::Node> docs = YAML::LoadAll(text);
    std::erase_if(docs, [](const YAML::Node& d) { return d.IsNull(); });
    if (docs.size() > 1) {
      return Status(ErrorCode::kInvalidArgument, source + ": holds " + std::to_string(docs.size()) +
                                                     " YAML documents; a configuration is one");
    }
    if (!docs.empty()) root = docs.front();
  } catch (const YAML::Exception& e) {
    return Status(ErrorCode::kInvalidArgument,
                  source + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  ConfigReader reader(root, source);
  describe(reader, value);
  return reader.finish();
}

template <typename T>
std::string to_yaml(T& value) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  ConfigWriter writer(out);
  describe(writer, value);
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

}  // namespace semexp::config
