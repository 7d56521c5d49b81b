// The only translation unit that includes toml++.
#include "lasercam/config.hpp"

#include <algorithm>
#include <map>
#include <fstream>
#include <sstream>

#include <toml++/toml.h>

namespace lasercam::config {

namespace detail {
struct State {
  std::string file;
  toml::table root;
  std::optional<ConfigError> first_error;
  // Keys read so far, per table node (shared by every Table over the same node), and the
  // path of each table opened, so that unknown keys can be reported everywhere.
  std::map<const void*, std::pair<std::string, std::shared_ptr<std::vector<std::string>>>> seen;
};
}  // namespace detail

namespace {

const toml::table& as_table(const void* node) { return *static_cast<const toml::table*>(node); }

const char* type_name(toml::node_type t) {
  switch (t) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a floating-point number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    default: return "nothing";
  }
}

void record(detail::State& st, const toml::source_region& where, std::string key,
            std::string message) {
  if (st.first_error) return;
  ConfigError e;
  e.file = st.file;
  e.line = static_cast<int>(where.begin.line);
  e.column = static_cast<int>(where.begin.column);
  e.key = std::move(key);
  e.message = std::move(message);
  st.first_error = std::move(e);
}

bool flatten_numbers(const toml::array& arr, std::vector<double>& out) {
  for (const toml::node& n : arr) {
    if (const auto* sub = n.as_array()) {
      if (!flatten_numbers(*sub, out)) return false;
    } else if (const auto* i = n.as_integer()) {
      out.push_back(static_cast<double>(i->get()));
    } else if (const auto* f = n.as_floating_point()) {
      out.push_back(f->get());
    } else {
      return false;
    }
  }
  return true;
}

}  // namespace

std::string ConfigError::to_string() const {
  std::ostringstream os;
  os << (file.empty() ? "<config>" : file);
  if (line > 0) os << ':' << line << ':' << column;
  os << ": ";
  if (!key.empty()) os << "key '" << key << "': ";
  os << message;
  return os.str();
}

Table::Table(std::shared_ptr<detail::State> state, const void* node, std::string prefix)
    : state_(std::move(state)),
      node_(node),
      prefix_(std::move(prefix)) {
  auto& entry = state_->seen[node_];
  if (!entry.second) entry = {prefix_, std::make_shared<std::vector<std::string>>()};
  seen_ = entry.second;
}

std::string Table::path(std::string_view key) const {
  return prefix_.empty() ? std::string(key) : prefix_ + "." + std::string(key);
}

bool Table::ok() const { return !state_->first_error.has_value(); }

bool Table::has(std::string_view key) const { return as_table(node_).contains(key); }

namespace {

// Looks `key` up, marks it read, and records an error for a missing required key.
const toml::node* lookup(const toml::table& tbl, detail::State& st, std::vector<std::string>& seen,
                         const std::string& path, std::string_view key, bool required) {
  seen.emplace_back(key);
  const toml::node* n = tbl.get(key);
  if (n == nullptr && required) record(st, tbl.source(), path, "missing required key");
  return n;
}

void wrong_type(detail::State& st, const toml::node& n, const std::string& path,
                const std::string& wanted) {
  record(st, n.source(), path,
         std::string("expected ") + wanted + ", found " + type_name(n.type()));
}

}  // namespace

#define LASERCAM_LOOKUP(required) \
  lookup(as_table(node_), *state_, *seen_, path(key), key, (required))

double Table::number(std::string_view key) {
  const toml::node* n = LASERCAM_LOOKUP(true);
  if (n == nullptr) return 0.0;
  if (auto v = n->value<double>(); v && (n->is_floating_point() || n->is_integer())) return *v;
  wrong_type(*state_, *n, path(key), "a number");
  return 0.0;
}

double Table::number(std::string_view key, double fallback) {
  if (!has(key)) {
    seen_->emplace_back(key);
    return fallback;
  }
  return number(key);
}

std::int64_t Table::integer(std::string_view key) {
  const toml::node* n = LASERCAM_LOOKUP(true);
  if (n == nullptr) return 0;
  if (const auto* i = n->as_integer()) return i->get();
  wrong_type(*state_, *n, path(key), "an integer");
  return 0;
}

std::int64_t Table::integer(std::string_view key, std::int64_t fallback) {
  if (!has(key)) {
    seen_->emplace_back(key);
    return fallback;
  }
  return integer(key);
}

std::string Table::string(std::string_view key) {
  const toml::node* n = LASERCAM_LOOKUP(true);
  if (n == nullptr) return {};
  if (const auto* s = n->as_string()) return s->get();
  wrong_type(*state_, *n, path(key), "a string");
  return {};
}

std::string Table::string(std::string_view key, std::string_view fallback) {
  if (!has(key)) {
    seen_->emplace_back(key);
    return std::string(fallback);
  }
  return string(key);
}

bool Table::boolean(std::string_view key) {
  const toml::node* n = LASERCAM_LOOKUP(true);
  if (n == nullptr) return false;
  if (const auto* b = n->as_boolean()) return b->get();
  wrong_type(*state_, *n, path(key), "a boolean");
  return false;
}

bool Table::boolean(std::string_view key, bool fallback) {
  if (!has(key)) {
    seen_->emplace_back(key);
    return fallback;
  }
  return boolean(key);
}

std::vector<double> Table::numbers(std::string_view key, std::size_t expected_size,
                                   bool required) {
  const toml::node* n = LASERCAM_LOOKUP(required);
  std::vector<double> out;
  if (n == nullptr) return out;
  const auto* arr = n->as_array();
  if (arr == nullptr || !flatten_numbers(*arr, out)) {
    wrong_type(*state_, *n, path(key), "an array of numbers");
    return {};
  }
  if (expected_size > 0 && out.size() != expected_size) {
    record(*state_, n->source(), path(key),
           "expected " + std::to_string(expected_size) + " numbers, found " +
               std::to_string(out.size()));
    return {};
  }
  return out;
}

std::vector<std::string> Table::strings(std::string_view key) {
  const toml::node* n = LASERCAM_LOOKUP(false);
  std::vector<std::string> out;
  if (n == nullptr) return out;
  const auto* arr = n->as_array();
  if (arr == nullptr) {
    wrong_type(*state_, *n, path(key), "an array of strings");
    return out;
  }
  for (const toml::node& e : *arr) {
    if (const auto* s = e.as_string()) {
      out.push_back(s->get());
    } else {
      wrong_type(*state_, e, path(key), "a string");
      return {};
    }
  }
  return out;
}

Isometry Table::transform(std::string_view key) {
  const toml::node* n = LASERCAM_LOOKUP(true);
  if (n == nullptr) return Isometry::Identity();
  if (n->is_array()) {
    std::vector<double> m = numbers(key, 16);
    if (m.size() != 16) return Isometry::Identity();
    Isometry T = transform_from_row_major(m.data());
    if (!is_rigid(T.matrix(), 1e-4)) {
      record(*state_, n->source(), path(key),
             "not a rigid transform (rotation must be orthonormal, bottom row 0 0 0 1)");
      return Isometry::Identity();
    }
    return T;
  }
  if (n->is_table()) {
    Table sub(state_, n->as_table(), path(key));
    const std::vector<double> t = sub.numbers("translation", 3);
    std::vector<double> rpy = sub.numbers("rpy_deg", 3, false);
    if (rpy.empty()) rpy = {0.0, 0.0, 0.0};
    sub.reject_unknown_keys();
    if (t.size() != 3 || rpy.size() != 3) return Isometry::Identity();
    return make_transform_rpy(deg_to_rad(rpy[0]), deg_to_rad(rpy[1]), deg_to_rad(rpy[2]),
                              Eigen::Vector3d(t[0], t[1], t[2]));
  }
  wrong_type(*state_, *n, path(key),
             "a 4x4 matrix or a table { translation = [...], rpy_deg = [...] }");
  return Isometry::Identity();
}

Isometry Table::transform(std::string_view key, const Isometry& fallback) {
  if (!has(key)) {
    seen_->emplace_back(key);
    return fallback;
  }
  return transform(key);
}

Table Table::table(std::string_view key) {
  const toml::node* n = LASERCAM_LOOKUP(true);
  if (n != nullptr && n->is_table()) return Table(state_, n->as_table(), path(key));
  if (n != nullptr) wrong_type(*state_, *n, path(key), "a table");
  // An empty table so that reading can go on; the error is already recorded.
  static const toml::table empty;
  return Table(state_, &empty, path(key));
}

std::optional<Table> Table::optional_table(std::string_view key) {
  if (!has(key)) {
    seen_->emplace_back(key);
    return std::nullopt;
  }
  return table(key);
}

std::vector<Table> Table::tables(std::string_view key) {
  const toml::node* n = LASERCAM_LOOKUP(false);
  std::vector<Table> out;
  if (n == nullptr) return out;
  const auto* arr = n->as_array();
  if (arr == nullptr) {
    wrong_type(*state_, *n, path(key), "an array of tables ([[" + path(key) + "]])");
    return out;
  }
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const toml::node& e = *arr->get(i);
    const std::string p = path(key) + "[" + std::to_string(i) + "]";
    if (const auto* t = e.as_table()) {
      out.emplace_back(Table(state_, t, p));
    } else {
      wrong_type(*state_, e, p, "a table");
    }
  }
  return out;
}

#undef LASERCAM_LOOKUP

void Table::check(bool condition, std::string_view key, std::string_view message) {
  if (condition) return;
  const toml::node* n = as_table(node_).get(key);
  record(*state_, n != nullptr ? n->source() : as_table(node_).source(), path(key),
         std::string(message));
}

void Table::reject_unknown_keys() {
  for (const auto& [k, v] : as_table(node_)) {
    if (std::find(seen_->begin(), seen_->end(), k.str()) == seen_->end()) {
      record(*state_, v.source(), path(k.str()), "unknown key");
      return;
    }
  }
}

namespace {

ConfigResult<std::shared_ptr<detail::State>> parse_into(std::string_view text,
                                                       std::string source_name) {
  auto st = std::make_shared<detail::State>();
  st->file = std::move(source_name);
  try {
    st->root = toml::parse(text, std::string_view(st->file));
  } catch (const toml::parse_error& e) {
    ConfigError err;
    err.file = st->file;
    err.line = static_cast<int>(e.source().begin.line);
    err.column = static_cast<int>(e.source().begin.column);
    err.message = "syntax error: " + std::string(e.description());
    return tl::unexpected(std::move(err));
  }
  return st;
}

}  // namespace

ConfigResult<Document> Document::parse_string(std::string_view text, std::string source_name) {
  auto st = parse_into(text, std::move(source_name));
  if (!st) return tl::unexpected(st.error());
  return Document(std::move(*st));
}

ConfigResult<Document> Document::parse_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    ConfigError err;
    err.file = path;
    err.message = "cannot open file";
    return tl::unexpected(std::move(err));
  }
  std::ostringstream buf;
  buf << in.rdbuf();
  return parse_string(buf.str(), path);
}

Table Document::root() { return Table(state_, &state_->root, ""); }

void Document::reject_unknown_keys() {
  // Copy first: building a Table may register into `seen`.
  const auto opened = state_->seen;
  for (const auto& [node, entry] : opened) Table(state_, node, entry.first).reject_unknown_keys();
}

std::optional<ConfigError> Document::error() const { return state_->first_error; }

}  // namespace lasercam::config
