// The PCD reader: header, ascii, binary and binary_compressed (LZF) data, all parsed here
// with every size checked against the file before anything is allocated or read.
//
// PCL's PCDReader is not used: its header parser keeps reading lines after DATA (binary
// data that happens to start with "COLUMNS" or "DATA" is taken for header lines), it throws
// std::out_of_range on short lines, and it faults on crafted binary_compressed data
// (docs/fuzzing.md). Files PCL writes, in each encoding, are read the same way PCL reads
// them (tests/ws_core/test_cloud_io.cpp compares).
#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

#include "core/cloud_io_detail.hpp"
#include "lasercam/ws/cloud_io.hpp"

namespace lasercam::ws {
namespace {

using detail::FieldRole;

static_assert(std::endian::native == std::endian::little, "PCD binary data is little endian");

constexpr std::uint64_t kMaxDimension = 0xFFFFFFFFu;  // WIDTH, HEIGHT, POINTS: uint32 in PCL
constexpr std::uint64_t kMaxCount = 1u << 20;         // elements of one field
constexpr std::uint64_t kMaxPointBytes = 1u << 24;    // bytes of one point
constexpr std::uint64_t kLzfMaxExpansion = 88;        // 3 bytes of LZF make at most 264
constexpr int kRoles = static_cast<int>(FieldRole::kCapture) + 1;

struct PcdField {
  std::string name;
  int size = 0;        // bytes of one element: 1, 2, 4 or 8
  char type = 0;       // F, I or U
  std::uint64_t count = 1;
  std::size_t offset = 0;  // bytes before it in a point (binary)
  std::size_t token = 0;   // values before it on a line (ascii)
};

struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint64_t width = 0, height = 1, points = 0;
  std::string data;
  std::size_t data_offset = 0;  // bytes before the data
  int data_line = 0;            // line number of the DATA line
  std::size_t step = 0;         // bytes of one point
  std::size_t values = 0;       // values of one point (ascii)
  std::optional<std::pair<int, int>> grid;
};

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> w;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t b = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > b) w.push_back(line.substr(b, i - b));
  }
  return w;
}

// The whole token as an unsigned integer no larger than `max`.
std::optional<std::uint64_t> parse_uint(std::string_view s, std::uint64_t max) {
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || v > max) return std::nullopt;
  return v;
}

// One line of the header: the key and its values (the key is words[0]).
struct HeaderLine {
  std::vector<std::string_view> words;
  int line_no = 0;
};

// Reads and checks the header, so that errors name the line and the field.
Result<PcdHeader> parse_header(const std::string& path, const std::string& text) {
  PcdHeader h;
  std::optional<HeaderLine> fields, sizes, types, counts;
  bool have_width = false, have_height = false, have_points = false;
  std::uint64_t points = 0;
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    const std::size_t eol = text.find('\n', pos);
    const std::size_t end = eol == std::string::npos ? text.size() : eol;
    const std::string_view line(text.data() + pos, end - pos);
    pos = eol == std::string::npos ? text.size() : eol + 1;
    ++line_no;
    const std::string where = path + ":" + std::to_string(line_no);
    const std::vector<std::string_view> words = split_words(line);
    if (words.empty()) continue;
    const std::string_view key = words[0];
    if (key[0] == '#') {
      if (auto g = detail::parse_grid_comment(line)) h.grid = g;
      continue;
    }
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    auto once = [&](std::optional<HeaderLine>& slot) -> Result<void> {
      if (slot) return fail(where, ": second ", std::string(key), " line (the first is line ",
                            std::to_string(slot->line_no), ")");
      slot = HeaderLine{words, line_no};
      return ok();
    };
    auto dimension = [&](std::uint64_t& out, bool& seen) -> Result<void> {
      if (seen) return fail(where, ": second ", std::string(key), " line");
      seen = true;
      std::optional<std::uint64_t> v;
      if (words.size() == 2) v = parse_uint(words[1], kMaxDimension);
      if (!v) return fail(where, ": malformed ", std::string(key), " (expected one integer, 0 to ",
                          std::to_string(kMaxDimension), ")");
      out = *v;
      return ok();
    };
    Result<void> r = ok();
    if (key == "FIELDS" || key == "COLUMNS") {
      r = once(fields);
    } else if (key == "SIZE") {
      r = once(sizes);
    } else if (key == "TYPE") {
      r = once(types);
    } else if (key == "COUNT") {
      r = once(counts);
    } else if (key == "WIDTH") {
      r = dimension(h.width, have_width);
    } else if (key == "HEIGHT") {
      r = dimension(h.height, have_height);
    } else if (key == "POINTS") {
      r = dimension(points, have_points);
    } else if (key == "DATA") {
      if (words.size() == 2) h.data = std::string(words[1]);
      if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
        return fail(where, ": DATA must be ascii, binary or binary_compressed");
      h.data_offset = pos;
      h.data_line = line_no;
      break;
    } else {
      return fail(where, ": unknown header keyword '", std::string(key), "' (not a PCD file?)");
    }
    if (!r) return tl::unexpected(r.error());
  }
  if (h.data.empty()) return fail(path, ": no DATA line (not a PCD file, or its header is cut short)");
  if (!fields || fields->words.size() < 2) return fail(path, ": no FIELDS line");
  const std::size_t nf = fields->words.size() - 1;
  for (std::size_t i = 0; i < nf; ++i) h.fields.push_back({std::string(fields->words[i + 1])});
  auto check_count = [&](const std::optional<HeaderLine>& l, const char* key) -> Result<void> {
    if (!l) return fail(path, ": no ", key, " line");
    if (l->words.size() - 1 != nf)
      return fail(path, ":", std::to_string(l->line_no), ": ", key, " has ",
                  std::to_string(l->words.size() - 1), " entries but FIELDS (line ",
                  std::to_string(fields->line_no), ") has ", std::to_string(nf));
    return ok();
  };
  if (auto r = check_count(sizes, "SIZE"); !r) return tl::unexpected(r.error());
  if (auto r = check_count(types, "TYPE"); !r) return tl::unexpected(r.error());
  if (counts) {
    if (auto r = check_count(counts, "COUNT"); !r) return tl::unexpected(r.error());
  }
  std::uint64_t step = 0, values = 0;
  for (std::size_t i = 0; i < nf; ++i) {
    PcdField& f = h.fields[i];
    const std::string_view s = sizes->words[i + 1];
    const std::string_view t = types->words[i + 1];
    const auto size = parse_uint(s, 8);
    if (!size || (*size != 1 && *size != 2 && *size != 4 && *size != 8))
      return fail(path, ":", std::to_string(sizes->line_no), ": SIZE '", std::string(s), "' of field '",
                  f.name, "' is not 1, 2, 4 or 8");
    if (t != "F" && t != "I" && t != "U")
      return fail(path, ":", std::to_string(types->line_no), ": TYPE '", std::string(t),
                  "' of field '", f.name, "' is not F, I or U");
    f.size = static_cast<int>(*size);
    f.type = t[0];
    if (f.type == 'F' && f.size != 4 && f.size != 8)
      return fail(path, ":", std::to_string(types->line_no), ": field '", f.name, "' is TYPE F with SIZE ",
                  std::to_string(f.size), " (F is 4 or 8 bytes)");
    if (counts) {
      const std::string_view c = counts->words[i + 1];
      const auto count = parse_uint(c, kMaxCount);
      if (!count || *count < 1)
        return fail(path, ":", std::to_string(counts->line_no), ": COUNT '", std::string(c),
                    "' of field '", f.name, "' is not 1 to ", std::to_string(kMaxCount));
      f.count = *count;
    }
    f.offset = static_cast<std::size_t>(step);
    f.token = static_cast<std::size_t>(values);
    step += f.count * static_cast<std::uint64_t>(f.size);
    values += f.count;
    if (step > kMaxPointBytes)
      return fail(path, ": a point of more than ", std::to_string(kMaxPointBytes), " bytes");
  }
  h.step = static_cast<std::size_t>(step);
  h.values = static_cast<std::size_t>(values);
  if (!have_width) return fail(path, ": no WIDTH line");
  const std::uint64_t wh = h.width * h.height;  // both at most 2^32 - 1: no overflow
  if (!have_points) points = wh;
  if (points != wh)
    return fail(path, ": POINTS ", std::to_string(points), " is not WIDTH x HEIGHT = ",
                std::to_string(h.width), " x ", std::to_string(h.height));
  h.points = points;
  return h;
}

// LZF (liblzf's format, as PCL writes binary_compressed): decodes `in` into exactly
// `out.size()` bytes, every run and back reference checked against both buffers.
Result<void> lzf_decode(const std::string& path, std::string_view in, std::vector<unsigned char>& out) {
  const auto* ip = reinterpret_cast<const unsigned char*>(in.data());
  const std::size_t n_in = in.size(), n_out = out.size();
  std::size_t i = 0, o = 0;
  auto corrupt = [&](const char* what) {
    return fail(path, ": binary_compressed data is corrupt: ", what, " at compressed byte ",
                std::to_string(i), " (", std::to_string(o), " of ", std::to_string(n_out),
                " bytes decoded)");
  };
  while (i < n_in) {
    const unsigned ctrl = ip[i++];
    if (ctrl < 32) {  // a literal run of ctrl + 1 bytes
      const std::size_t len = ctrl + 1;
      if (len > n_in - i) return corrupt("a literal run beyond the compressed data");
      if (len > n_out - o) return corrupt("more data than the uncompressed size");
      std::memcpy(out.data() + o, ip + i, len);
      i += len;
      o += len;
    } else {  // a back reference: length, then distance
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (i >= n_in) return corrupt("a back reference cut short");
        len += ip[i++];
      }
      if (i >= n_in) return corrupt("a back reference cut short");
      const std::size_t distance = (static_cast<std::size_t>(ctrl & 0x1f) << 8) + ip[i++] + 1;
      len += 2;
      if (distance > o) return corrupt("a back reference before the start of the data");
      if (len > n_out - o) return corrupt("more data than the uncompressed size");
      for (std::size_t k = 0; k < len; ++k, ++o) out[o] = out[o - distance];  // may overlap
    }
  }
  if (o != n_out)
    return fail(path, ": binary_compressed data decodes to ", std::to_string(o),
                " bytes, the header announces ", std::to_string(n_out));
  return ok();
}

double load_value(const unsigned char* p, char type, int size) {
  auto get = [p](auto v) {
    std::memcpy(&v, p, sizeof(v));
    return static_cast<double>(v);
  };
  if (type == 'F') return size == 4 ? get(float{}) : get(double{});
  if (type == 'I') {
    switch (size) {
      case 1: return get(std::int8_t{});
      case 2: return get(std::int16_t{});
      case 4: return get(std::int32_t{});
      default: return get(std::int64_t{});
    }
  }
  switch (size) {
    case 1: return get(std::uint8_t{});
    case 2: return get(std::uint16_t{});
    case 4: return get(std::uint32_t{});
    default: return get(std::uint64_t{});
  }
}

// One ascii value of a field of type/size; nullopt with `why` set when it is not one.
std::optional<double> parse_value(std::string_view s, char type, int size, std::string& why) {
  if (type == 'F') {
    if (!s.empty() && s[0] == '+') s.remove_prefix(1);
    double v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec == std::errc::result_out_of_range) {
      why = "is beyond double range";
      return std::nullopt;
    }
    if (ec != std::errc() || end != s.data() + s.size()) {
      why = "is not a number";
      return std::nullopt;
    }
    return v;
  }
  const int bits = 8 * size;
  if (type == 'I') {
    std::int64_t v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    const std::int64_t hi = bits == 64 ? std::numeric_limits<std::int64_t>::max()
                                       : (std::int64_t{1} << (bits - 1)) - 1;
    if (ec != std::errc() || end != s.data() + s.size() || v > hi || v < -hi - 1) {
      why = "is not an integer that fits I" + std::to_string(size);
      return std::nullopt;
    }
    return static_cast<double>(v);
  }
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  const std::uint64_t hi = bits == 64 ? std::numeric_limits<std::uint64_t>::max()
                                      : (std::uint64_t{1} << bits) - 1;
  if (ec != std::errc() || end != s.data() + s.size() || v > hi) {
    why = "is not an integer that fits U" + std::to_string(size);
    return std::nullopt;
  }
  return static_cast<double>(v);
}

// A field that feeds the cloud: its role and where its first element is.
struct Source {
  FieldRole role;
  const PcdField* field;
};

// The values of one point, by role.
struct PointValues {
  double v[kRoles] = {};
  std::uint32_t packed = 0;
};

// The shortest text that reads back as v.
std::string shown(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

}  // namespace

Result<Cloud> read_pcd(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path, ": cannot open: ", std::strerror(errno));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return fail(path, ": cannot read: ", std::strerror(errno));
  auto header = parse_header(path, text);
  if (!header) return tl::unexpected(header.error());
  const PcdHeader& h = *header;

  std::vector<Source> sources;
  bool has[kRoles] = {};
  for (const PcdField& f : h.fields) {
    const FieldRole role = detail::field_role(f.name);
    if (role == FieldRole::kIgnored || role == FieldRole::kRed || role == FieldRole::kGreen ||
        role == FieldRole::kBlue)
      continue;  // red/green/blue are PLY names; a PCD packs colour in rgb
    if (role == FieldRole::kRgbPacked && f.size != 4)
      return fail(path, ": field '", f.name, "' is not 4 bytes (F, U or I) as PCL packs colour");
    if (has[static_cast<int>(role)]) continue;  // the first of two fields of one role
    sources.push_back({role, &f});
    has[static_cast<int>(role)] = true;
  }
  for (auto [role, name] : {std::pair{FieldRole::kX, "x"}, {FieldRole::kY, "y"}, {FieldRole::kZ, "z"}}) {
    if (!has[static_cast<int>(role)]) return fail(path, ": no field '", name, "'");
  }

  // The data, checked against the file before anything is allocated for it.
  const std::size_t n = static_cast<std::size_t>(h.points);
  const std::string_view rest(text.data() + h.data_offset, text.size() - h.data_offset);
  std::vector<unsigned char> unpacked;  // binary_compressed: field after field
  std::vector<std::size_t> field_start;
  if (h.data == "binary") {
    if (n > rest.size() / h.step)
      return fail(path, ": data cut short: ", std::to_string(rest.size()), " bytes, ",
                  std::to_string(n), " points of ", std::to_string(h.step), " bytes need ",
                  std::to_string(static_cast<std::uint64_t>(n) * h.step));
  } else if (h.data == "binary_compressed") {
    if (rest.size() < 8) {
      if (n != 0) return fail(path, ": binary_compressed data cut short before its size words");
    } else {
      std::uint32_t sizes[2];
      std::memcpy(sizes, rest.data(), sizeof(sizes));
      const std::uint64_t packed = sizes[0], unpacked_size = sizes[1];
      if (packed > rest.size() - 8)
        return fail(path, ": compressed data cut short: ", std::to_string(rest.size() - 8),
                    " bytes of ", std::to_string(packed));
      if (unpacked_size != static_cast<std::uint64_t>(n) * h.step)
        return fail(path, ": uncompressed size ", std::to_string(unpacked_size), " is not ",
                    std::to_string(n), " points x ", std::to_string(h.step), " bytes");
      if (unpacked_size > packed * kLzfMaxExpansion)
        return fail(path, ": uncompressed size ", std::to_string(unpacked_size), " cannot come from ",
                    std::to_string(packed), " bytes of LZF (at most ",
                    std::to_string(kLzfMaxExpansion), " times as many)");
      unpacked.resize(static_cast<std::size_t>(unpacked_size));
      if (auto r = lzf_decode(path, rest.substr(8, static_cast<std::size_t>(packed)), unpacked); !r)
        return tl::unexpected(r.error());
    }
    std::size_t start = 0;
    for (const PcdField& f : h.fields) {
      field_start.push_back(start);
      start += n * f.count * static_cast<std::size_t>(f.size);
    }
  } else {  // ascii: one line a point; a file shorter than its POINTS costs nothing
    const std::size_t lines = static_cast<std::size_t>(std::count(rest.begin(), rest.end(), '\n')) + 1;
    if (n > lines)
      return fail(path, ": POINTS ", std::to_string(n), " but the data has ", std::to_string(lines),
                  " lines");
  }

  const bool organised = h.height > 1;
  const bool file_grid = has[static_cast<int>(FieldRole::kRow)] && has[static_cast<int>(FieldRole::kCol)];
  const bool want_grid = file_grid || (organised && h.width <= 65535 && h.height <= 65535);
  const bool want_rgb = has[static_cast<int>(FieldRole::kRgbPacked)];

  Cloud cloud;
  cloud.xyz.reserve(n);
  // Appends point i; `where` names the line (ascii) or the point (binary).
  auto add = [&](std::size_t i, const PointValues& pv, const auto& where) -> Result<void> {
    auto get = [&](FieldRole r) { return pv.v[static_cast<int>(r)]; };
    const double x = get(FieldRole::kX), y = get(FieldRole::kY), z = get(FieldRole::kZ);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
      return ok();  // organised clouds mark missing points with NaN
    constexpr double kFloatMax = std::numeric_limits<float>::max();
    for (FieldRole r : {FieldRole::kX, FieldRole::kY, FieldRole::kZ, FieldRole::kIntensity,
                        FieldRole::kWeight}) {
      if (!has[static_cast<int>(r)]) continue;
      const double v = get(r);
      if (std::isfinite(v) && std::abs(v) > kFloatMax) {
        const Source& s = *std::find_if(sources.begin(), sources.end(),
                                        [r](const Source& q) { return q.role == r; });
        return fail(where(), ": field '", s.field->name, "' value ", shown(v), " is beyond float range");
      }
    }
    for (FieldRole r : {FieldRole::kRow, FieldRole::kCol, FieldRole::kCapture}) {
      if (!has[static_cast<int>(r)]) continue;
      const double v = get(r);
      if (!(v >= 0.0 && v <= 65535.0)) {
        const Source& s = *std::find_if(sources.begin(), sources.end(),
                                        [r](const Source& q) { return q.role == r; });
        return fail(where(), ": field '", s.field->name, "' value ", shown(v), " is not within 0 to 65535");
      }
    }
    cloud.xyz.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    if (has[static_cast<int>(FieldRole::kIntensity)])
      cloud.intensity.push_back(static_cast<float>(get(FieldRole::kIntensity)));
    if (want_rgb) cloud.rgb.push_back(unpack_rgb(pv.packed));
    if (has[static_cast<int>(FieldRole::kWeight)])
      cloud.weight.push_back(static_cast<float>(get(FieldRole::kWeight)));
    if (want_grid) {
      if (file_grid) {
        cloud.row.push_back(static_cast<std::uint16_t>(get(FieldRole::kRow)));
        cloud.col.push_back(static_cast<std::uint16_t>(get(FieldRole::kCol)));
      } else {
        cloud.row.push_back(static_cast<std::uint16_t>(i / h.width));
        cloud.col.push_back(static_cast<std::uint16_t>(i % h.width));
      }
    }
    if (has[static_cast<int>(FieldRole::kTime)]) cloud.time_s.push_back(get(FieldRole::kTime));
    if (has[static_cast<int>(FieldRole::kCapture)])
      cloud.capture.push_back(static_cast<std::uint16_t>(get(FieldRole::kCapture)));
    return ok();
  };

  if (h.data == "ascii") {
    std::size_t pos = 0, i = 0;
    int line_no = h.data_line;
    while (pos < rest.size()) {
      const std::size_t eol = rest.find('\n', pos);
      const std::size_t end = eol == std::string_view::npos ? rest.size() : eol;
      const std::string_view line = rest.substr(pos, end - pos);
      pos = eol == std::string_view::npos ? rest.size() : eol + 1;
      ++line_no;
      const std::vector<std::string_view> words = split_words(line);
      if (words.empty()) continue;  // PCL skips empty lines too
      auto where = [&] { return path + ":" + std::to_string(line_no); };
      if (i == n)
        return fail(where(), ": more data than POINTS ", std::to_string(n), " announces");
      if (words.size() != h.values)
        return fail(where(), ": ", std::to_string(words.size()), " values, expected ",
                    std::to_string(h.values), " (one for each element of each field)");
      PointValues pv;
      for (const Source& s : sources) {
        const PcdField& f = *s.field;
        const std::string_view word = words[f.token];
        std::string why;
        std::optional<double> v;
        if (s.role == FieldRole::kRgbPacked) {
          // PCL writes a float rgb's bits as an unsigned integer; a float value is taken as is.
          if (auto u = parse_uint(word, 0xFFFFFFFFu)) {
            pv.packed = static_cast<std::uint32_t>(*u);
            continue;
          }
          v = parse_value(word, f.type, f.size, why);
          if (v && f.type == 'F') {
            if (std::isfinite(*v) && std::abs(*v) > std::numeric_limits<float>::max()) {
              why = "is beyond float range";
              v.reset();
            } else {
              pv.packed = std::bit_cast<std::uint32_t>(static_cast<float>(*v));
              continue;
            }
          } else if (v) {
            pv.packed = static_cast<std::uint32_t>(static_cast<std::int64_t>(*v));  // I4
            continue;
          }
        } else {
          v = parse_value(word, f.type, f.size, why);
        }
        if (!v)
          return fail(where(), ": field '", f.name, "' value '", std::string(word), "' ", why);
        pv.v[static_cast<int>(s.role)] = *v;
      }
      if (auto r = add(i, pv, where); !r) return tl::unexpected(r.error());
      ++i;
    }
    if (i != n)
      return fail(path, ": data cut short: ", std::to_string(i), " points of POINTS ", std::to_string(n));
  } else {
    const bool compressed = h.data == "binary_compressed";
    const auto* base = compressed ? unpacked.data() : reinterpret_cast<const unsigned char*>(rest.data());
    for (std::size_t i = 0; i < n; ++i) {
      PointValues pv;
      for (const Source& s : sources) {
        const PcdField& f = *s.field;
        const std::size_t at =
            compressed ? field_start[static_cast<std::size_t>(&f - h.fields.data())] +
                             i * f.count * static_cast<std::size_t>(f.size)
                       : i * h.step + f.offset;
        const unsigned char* p = base + at;
        if (s.role == FieldRole::kRgbPacked) std::memcpy(&pv.packed, p, 4);
        else pv.v[static_cast<int>(s.role)] = load_value(p, f.type, f.size);
      }
      auto where = [&] { return path + ": point " + std::to_string(i); };
      if (auto r = add(i, pv, where); !r) return tl::unexpected(r.error());
    }
  }

  if (want_rgb && cloud.weight.empty()) cloud.weight.assign(cloud.size(), 1.0f);
  if (want_grid) {
    if (h.grid) {
      cloud.grid_rows = h.grid->first;
      cloud.grid_cols = h.grid->second;
    } else if (!file_grid) {
      cloud.grid_rows = static_cast<int>(h.height);
      cloud.grid_cols = static_cast<int>(h.width);
    } else if (!cloud.empty()) {
      cloud.grid_rows = *std::max_element(cloud.row.begin(), cloud.row.end()) + 1;
      cloud.grid_cols = *std::max_element(cloud.col.begin(), cloud.col.end()) + 1;
    }
  }
  return cloud;
}

}  // namespace lasercam::ws
