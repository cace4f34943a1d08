#include "core/json_line.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/error.h"

namespace nco {

namespace {

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

class Parser {
 public:
  Parser(const std::string& text, const std::string& origin) : s_(text), origin_(origin) {}

  JsonObject object() {
    JsonObject out;
    skip_space();
    expect('{');
    skip_space();
    if (peek() == '}') {
      ++i_;
      return finish(out);
    }
    while (true) {
      skip_space();
      const std::string key = string();
      skip_space();
      expect(':');
      skip_space();
      out[key] = value();
      skip_space();
      if (peek() == ',') {
        ++i_;
        continue;
      }
      expect('}');
      return finish(out);
    }
  }

 private:
  JsonObject finish(JsonObject& out) {
    skip_space();
    if (i_ != s_.size()) fail("text after the object");
    return std::move(out);
  }

  JsonValue value() {
    const char c = peek();
    if (c == '"') return string();
    if (s_.compare(i_, 4, "true") == 0) return i_ += 4, JsonValue(true);
    if (s_.compare(i_, 5, "false") == 0) return i_ += 5, JsonValue(false);
    if (s_.compare(i_, 4, "null") == 0) return i_ += 4, JsonValue(std::nan(""));
    if (c == '{' || c == '[') fail("nested values are not supported");
    const char* begin = s_.c_str() + i_;
    char* end = nullptr;
    const double v = std::strtod(begin, &end);
    if (end == begin) fail("expected a value");
    i_ += static_cast<std::size_t>(end - begin);
    return v;
  }

  std::string string() {
    expect('"');
    std::string out;
    while (i_ < s_.size() && s_[i_] != '"') {
      char c = s_[i_++];
      if (c == '\\') {
        if (i_ >= s_.size()) fail("unfinished escape");
        const char e = s_[i_++];
        switch (e) {
          case 'n': c = '\n'; break;
          case 't': c = '\t'; break;
          case 'u':
            if (i_ + 4 > s_.size()) fail("unfinished \\u escape");
            c = static_cast<char>(std::strtol(s_.substr(i_, 4).c_str(), nullptr, 16));
            i_ += 4;
            break;
          default: c = e;
        }
      }
      out += c;
    }
    expect('"');
    return out;
  }

  void skip_space() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\r' || s_[i_] == '\n')) ++i_;
  }
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++i_;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw DataError(origin_ + ": not a flat JSON object at column " + std::to_string(i_ + 1) + ": " + what);
  }

  const std::string& s_;
  const std::string& origin_;
  std::size_t i_ = 0;
};

}  // namespace

JsonLine& JsonLine::add(const std::string& key, const std::string& value) {
  fields_.emplace_back(key, value);
  return *this;
}
JsonLine& JsonLine::add(const std::string& key, double value) {
  fields_.emplace_back(key, value);
  return *this;
}
JsonLine& JsonLine::add(const std::string& key, bool value) {
  fields_.emplace_back(key, value);
  return *this;
}

std::string JsonLine::str() const {
  std::string out = "{";
  for (std::size_t i = 0; i < fields_.size(); ++i) {
    if (i) out += ", ";
    out += quoted(fields_[i].first) + ": ";
    const auto& v = fields_[i].second;
    if (const auto* s = std::get_if<std::string>(&v)) {
      out += quoted(*s);
    } else if (const auto* d = std::get_if<double>(&v)) {
      out += number(*d);
    } else {
      out += std::get<bool>(v) ? "true" : "false";
    }
  }
  return out + "}";
}

JsonObject parse_json_line(const std::string& text, const std::string& origin) { return Parser(text, origin).object(); }

double json_number(const JsonObject& object, const std::string& key, double fallback) {
  const auto it = object.find(key);
  if (it == object.end()) return fallback;
  const auto* d = std::get_if<double>(&it->second);
  return d && std::isfinite(*d) ? *d : fallback;
}

std::string json_string(const JsonObject& object, const std::string& key) {
  const auto it = object.find(key);
  if (it == object.end()) return "";
  const auto* s = std::get_if<std::string>(&it->second);
  return s ? *s : "";
}

}  // namespace nco
