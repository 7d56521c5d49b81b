// TOML configuration reading whose errors name the file, line and key.
//
// Config is data: each program declares a plain struct with defaults and one function that
// fills it from a config::Table. Reading a missing required key, a value of the wrong type,
// or a value out of range records an error (the first one wins) and the reader carries on,
// so parse functions stay straight-line code:
//
//   auto cfg = config::load<SickConfig>(path, [](config::Table& t) {
//     SickConfig c;
//     c.device = t.string("device");
//     c.baud = static_cast<int>(t.integer("baud", c.baud));
//     t.check(c.baud == 9600 || c.baud == 500000, "baud", "must be 9600 or 500000");
//     return c;
//   });
//   if (!cfg) { log(cfg.error().to_string()); return 78; }
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <tl/expected.hpp>

#include "lasercam/transform.hpp"

namespace lasercam::config {

struct ConfigError {
  std::string file;
  int line = 0;  // 1-based; 0 when unknown
  int column = 0;
  std::string key;  // dotted path ("sick.baud"); empty for syntax errors
  std::string message;

  // "file:line:column: key 'sick.baud': expected an integer, found a string"
  [[nodiscard]] std::string to_string() const;
};

template <typename T>
using ConfigResult = tl::expected<T, ConfigError>;

namespace detail {
struct State;
}

class Table {
 public:
  // Required values: when absent or of the wrong type an error is recorded and a zero value
  // is returned. Integers are accepted where a number is asked for.
  double number(std::string_view key);
  std::int64_t integer(std::string_view key);
  std::string string(std::string_view key);
  bool boolean(std::string_view key);
  // Optional values: the fallback when absent; an error when present with the wrong type.
  double number(std::string_view key, double fallback);
  std::int64_t integer(std::string_view key, std::int64_t fallback);
  std::string string(std::string_view key, std::string_view fallback);
  bool boolean(std::string_view key, bool fallback);

  // An array of numbers (nested arrays are flattened, so [[1,0],[0,1]] reads as 4 numbers).
  // expected_size > 0 records an error for any other length. Absent: empty (and an error when
  // required).
  std::vector<double> numbers(std::string_view key, std::size_t expected_size = 0,
                              bool required = true);
  std::vector<std::string> strings(std::string_view key);  // optional; empty when absent

  // A rigid transform, written either as a 4x4 matrix (16 numbers, row-major, or 4 rows) or
  // as a table { translation = [x, y, z], rpy_deg = [roll, pitch, yaw] }. A matrix that is not
  // rigid is an error. Absent: the fallback if given, else an error.
  Isometry transform(std::string_view key);
  Isometry transform(std::string_view key, const Isometry& fallback);

  Table table(std::string_view key);  // required sub-table
  std::optional<Table> optional_table(std::string_view key);
  std::vector<Table> tables(std::string_view key);  // array of tables; empty when absent

  [[nodiscard]] bool has(std::string_view key) const;
  // Records an error at `key`'s line unless `condition` holds (range checks).
  void check(bool condition, std::string_view key, std::string_view message);
  // Records an error for every key of this table that nothing has read (typos).
  void reject_unknown_keys();
  // The dotted path of a key of this table.
  [[nodiscard]] std::string path(std::string_view key) const;
  [[nodiscard]] bool ok() const;

 private:
  friend class Document;
  Table(std::shared_ptr<detail::State> state, const void* node, std::string prefix);

  std::shared_ptr<detail::State> state_;
  const void* node_;  // the toml::table this reads
  std::string prefix_;
  std::shared_ptr<std::vector<std::string>> seen_;
};

class Document {
 public:
  static ConfigResult<Document> parse_file(const std::string& path);
  // `source_name` stands for the file name in errors.
  static ConfigResult<Document> parse_string(std::string_view text, std::string source_name);

  Table root();
  // Records an error for the first key, in any table read so far, that nothing has read.
  void reject_unknown_keys();
  // The first error recorded by any Table of this document.
  [[nodiscard]] std::optional<ConfigError> error() const;

 private:
  explicit Document(std::shared_ptr<detail::State> state) : state_(std::move(state)) {}
  std::shared_ptr<detail::State> state_;
};

// Parses `path` and fills a T with `parse(Table&)`; unread keys are reported as unknown.
template <typename T, typename Parse>
ConfigResult<T> load(const std::string& path, Parse&& parse) {
  auto doc = Document::parse_file(path);
  if (!doc) return tl::unexpected(doc.error());
  Table root = doc->root();
  T value = parse(root);
  doc->reject_unknown_keys();
  if (auto err = doc->error()) return tl::unexpected(*err);
  return value;
}

template <typename T, typename Parse>
ConfigResult<T> load_string(std::string_view text, std::string source_name, Parse&& parse) {
  auto doc = Document::parse_string(text, std::move(source_name));
  if (!doc) return tl::unexpected(doc.error());
  Table root = doc->root();
  T value = parse(root);
  doc->reject_unknown_keys();
  if (auto err = doc->error()) return tl::unexpected(*err);
  return value;
}

}  // namespace lasercam::config
