// A small JSON writer for summaries and reports (no DOM): objects and arrays nest, commas
// are placed for you, strings are escaped, non-finite numbers become null.
//
//   JsonWriter j(std::cout);
//   j.begin_object();
//   j.key("points").value(123);
//   j.key("sweeps").begin_array(); j.value("a"); j.end_array();
//   j.end_object();
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ostream>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace lasercam::ws {

class JsonWriter {
 public:
  explicit JsonWriter(std::ostream& out, bool pretty = true) : out_(out), pretty_(pretty) {}

  JsonWriter& begin_object() { return open('{'); }
  JsonWriter& end_object() { return close('}'); }
  JsonWriter& begin_array() { return open('['); }
  JsonWriter& end_array() { return close(']'); }

  JsonWriter& key(std::string_view k) {
    separate();
    write_string(k);
    out_ << (pretty_ ? ": " : ":");
    after_key_ = true;
    return *this;
  }

  JsonWriter& value(std::string_view s) {
    separate();
    write_string(s);
    return *this;
  }
  JsonWriter& value(const char* s) { return value(std::string_view(s)); }
  JsonWriter& value(const std::string& s) { return value(std::string_view(s)); }
  JsonWriter& value(bool b) {
    separate();
    out_ << (b ? "true" : "false");
    return *this;
  }
  JsonWriter& value(double d) {
    separate();
    if (!std::isfinite(d)) {
      out_ << "null";
    } else {
      char buf[32];
      std::snprintf(buf, sizeof(buf), "%.10g", d);
      out_ << buf;
    }
    return *this;
  }
  JsonWriter& value(float f) { return value(static_cast<double>(f)); }
  template <typename I>
    requires std::is_integral_v<I>
  JsonWriter& value(I i) {
    separate();
    out_ << static_cast<long long>(i);
    return *this;
  }
  JsonWriter& null() {
    separate();
    out_ << "null";
    return *this;
  }

  // key(k).value(v) in one call.
  template <typename V>
  JsonWriter& field(std::string_view k, const V& v) {
    key(k);
    return value(v);
  }

 private:
  JsonWriter& open(char c) {
    separate();
    out_ << c;
    first_.push_back(true);
    return *this;
  }
  JsonWriter& close(char c) {
    const bool empty = first_.back();
    first_.pop_back();
    if (pretty_ && !empty) newline();
    out_ << c;
    if (first_.empty()) out_ << '\n';
    return *this;
  }
  void newline() {
    out_ << '\n';
    for (std::size_t i = 0; i < first_.size(); ++i) out_ << "  ";
  }
  // Before a value or key: a comma unless first in its container, nothing after a key.
  void separate() {
    if (after_key_) {
      after_key_ = false;
      return;
    }
    if (first_.empty()) return;
    if (!first_.back()) out_ << ',';
    first_.back() = false;
    if (pretty_) newline();
  }
  void write_string(std::string_view s) {
    out_ << '"';
    for (const char ch : s) {
      const auto c = static_cast<unsigned char>(ch);
      switch (c) {
        case '"': out_ << "\\\""; break;
        case '\\': out_ << "\\\\"; break;
        case '\n': out_ << "\\n"; break;
        case '\r': out_ << "\\r"; break;
        case '\t': out_ << "\\t"; break;
        default:
          if (c < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof(buf), "\\u%04x", c);
            out_ << buf;
          } else {
            out_ << ch;
          }
      }
    }
    out_ << '"';
  }

  std::ostream& out_;
  bool pretty_;
  std::vector<bool> first_;
  bool after_key_ = false;
};

}  // namespace lasercam::ws
