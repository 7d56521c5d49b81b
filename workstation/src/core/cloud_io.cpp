// Cloud files without PCL: the PCD and PLY writers, the PLY reader, and dispatch by
// extension. The PCD reader is in cloud_io_pcd.cpp.
#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string_view>
#include <vector>

#include "core/cloud_io_detail.hpp"
#include "lasercam/ws/cloud_io.hpp"

namespace lasercam::ws {
namespace detail {

FieldRole field_role(std::string_view name) {
  std::string n(name);
  std::transform(n.begin(), n.end(), n.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (n == "x") return FieldRole::kX;
  if (n == "y") return FieldRole::kY;
  if (n == "z") return FieldRole::kZ;
  if (n == "intensity" || n == "scalar_intensity" || n == "reflectivity" || n == "reflectance")
    return FieldRole::kIntensity;
  if (n == "rgb" || n == "rgba") return FieldRole::kRgbPacked;
  if (n == "red" || n == "diffuse_red") return FieldRole::kRed;
  if (n == "green" || n == "diffuse_green") return FieldRole::kGreen;
  if (n == "blue" || n == "diffuse_blue") return FieldRole::kBlue;
  if (n == "weight") return FieldRole::kWeight;
  if (n == "row") return FieldRole::kRow;
  if (n == "col") return FieldRole::kCol;
  if (n == "time") return FieldRole::kTime;
  if (n == "capture") return FieldRole::kCapture;
  return FieldRole::kIgnored;
}

std::optional<std::pair<int, int>> parse_grid_comment(std::string_view line) {
  const auto at = line.find("lasercam grid ");
  if (at == std::string_view::npos) return std::nullopt;
  std::istringstream in(std::string(line.substr(at + 14)));
  int rows = 0, cols = 0;
  if (!(in >> rows >> cols) || rows < 0 || cols < 0 || rows > 65535 || cols > 65535)
    return std::nullopt;
  return std::make_pair(rows, cols);
}

}  // namespace detail

namespace {

using detail::FieldRole;

std::string lower_extension(const std::string& path) {
  const auto dot = path.find_last_of('.');
  const auto slash = path.find_last_of('/');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// Checks that every present attribute has one entry per point.
Result<void> check_sizes(const std::string& path, const Cloud& c) {
  const std::size_t n = c.size();
  auto bad = [&](const auto& v) { return !v.empty() && v.size() != n; };
  const char* name = nullptr;
  if (bad(c.intensity)) name = "intensity";
  else if (bad(c.rgb)) name = "rgb";
  else if (bad(c.weight)) name = "weight";
  else if (bad(c.row)) name = "row";
  else if (bad(c.col)) name = "col";
  else if (bad(c.time_s)) name = "time";
  else if (bad(c.capture)) name = "capture";
  if (name != nullptr)
    return fail(path, ": cannot write: attribute '", name, "' does not have one entry per point");
  return ok();
}

// One output field: name, PCD type letter and size, PLY type name, and how to store point i.
struct OutField {
  const char* name;
  char pcd_type;
  int size;
  const char* ply_type;
  void (*put)(const Cloud&, std::size_t, unsigned char*);
};

template <typename T>
void store(unsigned char* dst, T v) {
  std::memcpy(dst, &v, sizeof(T));
}

// The fields a cloud writes, in order; `ply` splits colour into red/green/blue uchar.
std::vector<OutField> out_fields(const Cloud& c, bool ply) {
  std::vector<OutField> f;
  f.push_back({"x", 'F', 4, "float", [](const Cloud& cl, std::size_t i, unsigned char* d) {
                 store(d, cl.xyz[i].x());
               }});
  f.push_back({"y", 'F', 4, "float", [](const Cloud& cl, std::size_t i, unsigned char* d) {
                 store(d, cl.xyz[i].y());
               }});
  f.push_back({"z", 'F', 4, "float", [](const Cloud& cl, std::size_t i, unsigned char* d) {
                 store(d, cl.xyz[i].z());
               }});
  if (!c.rgb.empty()) {
    if (ply) {
      f.push_back({"red", 'U', 1, "uchar", [](const Cloud& cl, std::size_t i, unsigned char* d) {
                     *d = cl.rgb[i].r;
                   }});
      f.push_back({"green", 'U', 1, "uchar",
                   [](const Cloud& cl, std::size_t i, unsigned char* d) { *d = cl.rgb[i].g; }});
      f.push_back({"blue", 'U', 1, "uchar", [](const Cloud& cl, std::size_t i, unsigned char* d) {
                     *d = cl.rgb[i].b;
                   }});
    }
  }
  if (!c.intensity.empty())
    f.push_back({"intensity", 'F', 4, "float",
                 [](const Cloud& cl, std::size_t i, unsigned char* d) {
                   store(d, cl.intensity[i]);
                 }});
  if (!c.rgb.empty() && !ply)
    f.push_back({"rgb", 'F', 4, "", [](const Cloud& cl, std::size_t i, unsigned char* d) {
                   store(d, std::bit_cast<float>(pack_rgb(cl.rgb[i])));
                 }});
  if (!c.weight.empty())
    f.push_back({"weight", 'F', 4, "float", [](const Cloud& cl, std::size_t i, unsigned char* d) {
                   store(d, cl.weight[i]);
                 }});
  if (!c.row.empty())
    f.push_back({"row", 'U', 2, "ushort", [](const Cloud& cl, std::size_t i, unsigned char* d) {
                   store(d, cl.row[i]);
                 }});
  if (!c.col.empty())
    f.push_back({"col", 'U', 2, "ushort", [](const Cloud& cl, std::size_t i, unsigned char* d) {
                   store(d, cl.col[i]);
                 }});
  if (!c.time_s.empty())
    f.push_back({"time", 'F', 8, "double", [](const Cloud& cl, std::size_t i, unsigned char* d) {
                   store(d, cl.time_s[i]);
                 }});
  if (!c.capture.empty())
    f.push_back({"capture", 'U', 2, "ushort",
                 [](const Cloud& cl, std::size_t i, unsigned char* d) {
                   store(d, cl.capture[i]);
                 }});
  return f;
}

// Packs every point's fields back to back (little-endian host assumed, as PCL does).
std::vector<unsigned char> pack_points(const Cloud& c, const std::vector<OutField>& fields) {
  static_assert(std::endian::native == std::endian::little, "writers assume little endian");
  std::size_t step = 0;
  for (const OutField& f : fields) step += static_cast<std::size_t>(f.size);
  std::vector<unsigned char> data(step * c.size());
  if (data.empty()) return data;  // an empty cloud: no bytes (and no offsets into a null buffer)
  // Field by field: each pass is one simple strided loop.
  std::size_t offset = 0;
  for (const OutField& f : fields) {
    unsigned char* p = data.data() + offset;
    for (std::size_t i = 0; i < c.size(); ++i, p += step) f.put(c, i, p);
    offset += static_cast<std::size_t>(f.size);
  }
  return data;
}

Result<void> write_file(const std::string& path, const std::string& header,
                        const std::vector<unsigned char>& data) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return fail(path, ": cannot open for writing: ", std::strerror(errno));
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  if (!data.empty())
    out.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
  out.flush();
  if (!out) return fail(path, ": write failed: ", std::strerror(errno));
  return ok();
}

// ---- PLY reading --------------------------------------------------------------------

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

std::optional<PlyType> ply_type(const std::string& s) {
  if (s == "char" || s == "int8") return PlyType::kInt8;
  if (s == "uchar" || s == "uint8") return PlyType::kUint8;
  if (s == "short" || s == "int16") return PlyType::kInt16;
  if (s == "ushort" || s == "uint16") return PlyType::kUint16;
  if (s == "int" || s == "int32") return PlyType::kInt32;
  if (s == "uint" || s == "uint32") return PlyType::kUint32;
  if (s == "float" || s == "float32") return PlyType::kFloat32;
  if (s == "double" || s == "float64") return PlyType::kFloat64;
  return std::nullopt;
}

std::size_t ply_size(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8: return 1;
    case PlyType::kInt16:
    case PlyType::kUint16: return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 1;
}

bool ply_is_float(PlyType t) { return t == PlyType::kFloat32 || t == PlyType::kFloat64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
  FieldRole role = FieldRole::kIgnored;
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> props;
};

enum class PlyFormat { kAscii, kBinaryLE, kBinaryBE };

template <typename T>
T load_swapped(const unsigned char* p, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

double load_binary(const unsigned char* p, PlyType t, bool swap) {
  switch (t) {
    case PlyType::kInt8: return static_cast<std::int8_t>(*p);
    case PlyType::kUint8: return *p;
    case PlyType::kInt16: return load_swapped<std::int16_t>(p, swap);
    case PlyType::kUint16: return load_swapped<std::uint16_t>(p, swap);
    case PlyType::kInt32: return load_swapped<std::int32_t>(p, swap);
    case PlyType::kUint32: return load_swapped<std::uint32_t>(p, swap);
    case PlyType::kFloat32: return load_swapped<float>(p, swap);
    case PlyType::kFloat64: return load_swapped<double>(p, swap);
  }
  return 0.0;
}

// Reads element values one at a time from binary or ascii data.
class PlyValues {
 public:
  PlyValues(PlyFormat format, const std::string& data, std::size_t pos, int line)
      : format_(format), data_(data), pos_(pos), line_(line) {}

  // False when the data ends (or an ascii token is not a number).
  bool next(PlyType t, double& v) {
    if (format_ == PlyFormat::kAscii) {
      while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) {
        if (data_[pos_] == '\n') ++line_;
        ++pos_;
      }
      if (pos_ >= data_.size()) return false;
      const char* begin = data_.c_str() + pos_;
      char* end = nullptr;
      v = std::strtod(begin, &end);
      if (end == begin) return false;
      pos_ += static_cast<std::size_t>(end - begin);
      return true;
    }
    const std::size_t n = ply_size(t);
    if (pos_ + n > data_.size()) return false;
    v = load_binary(reinterpret_cast<const unsigned char*>(data_.data()) + pos_, t,
                    format_ == PlyFormat::kBinaryBE);
    pos_ += n;
    return true;
  }

  // Bytes not yet read.
  [[nodiscard]] std::size_t remaining() const { return data_.size() - pos_; }
  // Ascii: the line of the last value read.
  [[nodiscard]] int line() const { return line_; }

 private:
  PlyFormat format_;
  const std::string& data_;
  std::size_t pos_;
  int line_;
};

// A finite colour value to a byte (float colours are 0..1; out-of-range values are clamped).
std::uint8_t colour_byte(double v, PlyType t) {
  const double scaled = ply_is_float(t) ? v * 255.0 : v;
  return static_cast<std::uint8_t>(std::lround(std::clamp(scaled, 0.0, 255.0)));
}

}  // namespace

Result<CloudFormat> cloud_format_of(const std::string& path) {
  const std::string ext = lower_extension(path);
  if (ext == "pcd") return CloudFormat::kPcd;
  if (ext == "ply") return CloudFormat::kPly;
  if (ext == "las") return CloudFormat::kLas;
  if (ext == "laz")
    return fail(path, ": LAZ (compressed LAS) is not supported: decompress it to .las first "
                "(e.g. laszip -i FILE.laz -o FILE.las)");
  return fail(path, ": unknown cloud format '.", ext, "' (expected .pcd, .ply or .las)");
}

Result<CloudFormat> cloud_format_named(const std::string& name) {
  auto f = cloud_format_of("." + name);
  if (!f) return fail("unknown cloud format '", name, "' (expected pcd, ply or las)");
  return f;
}

const char* cloud_extension(CloudFormat format) {
  switch (format) {
    case CloudFormat::kPcd: return "pcd";
    case CloudFormat::kPly: return "ply";
    case CloudFormat::kLas: return "las";
  }
  return "";
}

Result<Cloud> read_cloud(const std::string& path) {
  auto format = cloud_format_of(path);
  if (!format) return tl::unexpected(format.error());
  switch (*format) {
    case CloudFormat::kPcd: return read_pcd(path);
    case CloudFormat::kPly: return read_ply(path);
    case CloudFormat::kLas: return read_las(path);
  }
  return fail(path, ": unknown cloud format");
}

Result<void> write_cloud(const std::string& path, const Cloud& cloud) {
  auto format = cloud_format_of(path);
  if (!format) return tl::unexpected(format.error());
  switch (*format) {
    case CloudFormat::kPcd: return write_pcd(path, cloud);
    case CloudFormat::kPly: return write_ply(path, cloud);
    case CloudFormat::kLas: return write_las(path, cloud);
  }
  return fail(path, ": unknown cloud format");
}

Result<void> write_pcd(const std::string& path, const Cloud& cloud) {
  if (auto r = check_sizes(path, cloud); !r) return r;
  const std::vector<OutField> fields = out_fields(cloud, false);
  std::ostringstream h;
  h << "# .PCD v0.7 - Point Cloud Data file format\n";
  if (cloud.grid_rows > 0 && cloud.grid_cols > 0)
    h << "# lasercam grid " << cloud.grid_rows << ' ' << cloud.grid_cols << '\n';
  h << "VERSION 0.7\nFIELDS";
  for (const OutField& f : fields) h << ' ' << f.name;
  h << "\nSIZE";
  for (const OutField& f : fields) h << ' ' << f.size;
  h << "\nTYPE";
  for (const OutField& f : fields) h << ' ' << f.pcd_type;
  h << "\nCOUNT";
  for (std::size_t i = 0; i < fields.size(); ++i) h << " 1";
  h << "\nWIDTH " << cloud.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << cloud.size()
    << "\nDATA binary\n";
  return write_file(path, h.str(), pack_points(cloud, fields));
}

Result<void> write_ply(const std::string& path, const Cloud& cloud) {
  if (auto r = check_sizes(path, cloud); !r) return r;
  const std::vector<OutField> fields = out_fields(cloud, true);
  std::ostringstream h;
  h << "ply\nformat binary_little_endian 1.0\ncomment written by lasercam\n";
  if (cloud.grid_rows > 0 && cloud.grid_cols > 0)
    h << "comment lasercam grid " << cloud.grid_rows << ' ' << cloud.grid_cols << '\n';
  h << "element vertex " << cloud.size() << '\n';
  for (const OutField& f : fields) h << "property " << f.ply_type << ' ' << f.name << '\n';
  h << "end_header\n";
  return write_file(path, h.str(), pack_points(cloud, fields));
}

Result<Cloud> read_ply(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path, ": cannot open: ", std::strerror(errno));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse_ply(text, path);
}

Result<Cloud> parse_ply(const std::string& text, const std::string& source) {
  // Header: lines up to "end_header".
  std::size_t pos = 0;
  int line_no = 0;
  PlyFormat format = PlyFormat::kAscii;
  bool have_format = false;
  std::vector<PlyElement> elements;
  std::optional<std::pair<int, int>> grid;
  bool ended = false;
  while (pos < text.size()) {
    const std::size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) break;
    std::string line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string key;
    words >> key;
    const std::string where = source + ":" + std::to_string(line_no);
    if (line_no == 1) {
      if (key != "ply") return fail(source, ": not a PLY file (first line is not 'ply')");
      continue;
    }
    if (key.empty() || key == "obj_info") continue;
    if (key == "comment") {
      if (auto g = detail::parse_grid_comment(line)) grid = g;
      continue;
    }
    if (key == "end_header") {
      ended = true;
      break;
    }
    if (key == "format") {
      std::string f;
      words >> f;
      if (f == "ascii") format = PlyFormat::kAscii;
      else if (f == "binary_little_endian") format = PlyFormat::kBinaryLE;
      else if (f == "binary_big_endian") format = PlyFormat::kBinaryBE;
      else return fail(where, ": unknown format '", f, "'");
      have_format = true;
    } else if (key == "element") {
      PlyElement e;
      long long count = -1;
      std::string extra;
      if (!(words >> e.name >> count) || count < 0 || (words >> extra))
        return fail(where, ": malformed element line '", line, "'");
      e.count = static_cast<std::size_t>(count);
      elements.push_back(std::move(e));
    } else if (key == "property") {
      if (elements.empty()) return fail(where, ": property before any element");
      PlyProperty p;
      std::string type;
      words >> type;
      if (type == "list") {
        std::string ct, it;
        words >> ct >> it >> p.name;
        auto c = ply_type(ct);
        auto t = ply_type(it);
        if (!c || !t || p.name.empty()) return fail(where, ": malformed list property '", line, "'");
        if (ply_is_float(*c)) return fail(where, ": list count of '", p.name, "' is not an integer");
        p.is_list = true;
        p.count_type = *c;
        p.type = *t;
      } else {
        words >> p.name;
        auto t = ply_type(type);
        if (!t) return fail(where, ": unknown type '", type, "' of property '", p.name, "'");
        if (p.name.empty()) return fail(where, ": property without a name");
        p.type = *t;
      }
      p.role = detail::field_role(p.name);
      elements.back().props.push_back(std::move(p));
    } else {
      return fail(where, ": unknown header keyword '", key, "'");
    }
  }
  if (!ended) return fail(source, ": no 'end_header' line");
  if (!have_format) return fail(source, ": no 'format' line");

  const auto vertex = std::find_if(elements.begin(), elements.end(),
                                   [](const PlyElement& e) { return e.name == "vertex"; });
  if (vertex == elements.end()) return fail(source, ": no 'vertex' element");
  bool has[16] = {};
  for (const PlyProperty& p : vertex->props) {
    if (p.role == FieldRole::kIgnored) continue;
    if (p.is_list) return fail(source, ": vertex property '", p.name, "' is a list");
    has[static_cast<int>(p.role)] = true;
  }
  for (auto [role, name] : {std::pair{FieldRole::kX, "x"}, {FieldRole::kY, "y"},
                            {FieldRole::kZ, "z"}}) {
    if (!has[static_cast<int>(role)]) return fail(source, ": vertex element has no property '", name, "'");
  }

  // Every element count against what follows the header, before anything is read or
  // allocated: binary, each element's smallest size (lists empty); ascii, one line an element.
  if (format == PlyFormat::kAscii) {
    const std::string_view body(text.data() + pos, text.size() - pos);
    const std::size_t lines = static_cast<std::size_t>(std::count(body.begin(), body.end(), '\n')) +
                              (!body.empty() && body.back() != '\n' ? 1 : 0);
    std::size_t left = lines;
    for (const PlyElement& e : elements) {
      if (e.count > left)
        return fail(source, ": header announces ", std::to_string(e.count), " '", e.name,
                    "' elements, but only ", std::to_string(left), " of the ", std::to_string(lines),
                    " lines after end_header are left for them (ascii has one line per element)");
      left -= e.count;
    }
  } else {
    std::size_t left = text.size() - pos;
    for (const PlyElement& e : elements) {
      std::size_t least = 0;  // bytes
      bool fixed = true;
      for (const PlyProperty& p : e.props) {
        least += ply_size(p.is_list ? p.count_type : p.type);
        fixed = fixed && !p.is_list;
      }
      if (least == 0) continue;  // no properties: nothing to read
      if (e.count > left / least) {
        const std::size_t at = left / least;  // the element the data ends in
        std::string property;
        if (fixed) {
          std::size_t off = 0;
          for (const PlyProperty& p : e.props) {
            off += ply_size(p.type);
            if (off > left - at * least) {
              property = " (property '" + p.name + "')";
              break;
            }
          }
        }
        return fail(source, ": data ends in ", e.name, " ", std::to_string(at), " of ",
                    std::to_string(e.count), property, ": ", std::to_string(left),
                    " bytes left for elements of ", fixed ? "" : "at least ", std::to_string(least),
                    " bytes");
      }
      left -= e.count * least;
    }
  }

  Cloud cloud;
  const std::size_t n = vertex->count;
  const std::size_t n_reserve = std::min(n, text.size() - pos);
  const bool want_rgb = has[static_cast<int>(FieldRole::kRed)] ||
                        has[static_cast<int>(FieldRole::kGreen)] ||
                        has[static_cast<int>(FieldRole::kBlue)];
  cloud.xyz.reserve(n_reserve);
  if (has[static_cast<int>(FieldRole::kIntensity)]) cloud.intensity.reserve(n_reserve);
  if (want_rgb) cloud.rgb.reserve(n_reserve);
  if (has[static_cast<int>(FieldRole::kWeight)]) cloud.weight.reserve(n_reserve);
  const bool want_grid = has[static_cast<int>(FieldRole::kRow)] && has[static_cast<int>(FieldRole::kCol)];
  if (has[static_cast<int>(FieldRole::kTime)]) cloud.time_s.reserve(n_reserve);
  if (has[static_cast<int>(FieldRole::kCapture)]) cloud.capture.reserve(n_reserve);

  PlyValues values(format, text, pos, line_no + 1);
  for (const PlyElement& e : elements) {
    const bool is_vertex = &e == &*vertex;
    if (e.props.empty()) continue;  // nothing to read, however many the header announces
    for (std::size_t i = 0; i < e.count; ++i) {
      Eigen::Vector3d p(0, 0, 0);
      double intensity = 0, weight = Cloud::kNoColour, time = 0, row = 0, col = 0, capture = 0;
      Rgb rgb;
      // Ascii: the line; binary: the element.
      auto where = [&]() {
        return format == PlyFormat::kAscii ? source + ":" + std::to_string(values.line())
                                           : source + ": " + e.name + " " + std::to_string(i);
      };
      // A value that does not fit the cloud's attribute: an error, never a silent conversion.
      std::optional<Error> bad;
      auto shown = [](double v) {  // the shortest text that reads back as v
        char buf[32];
        const auto r = std::to_chars(buf, buf + sizeof(buf), v);
        return std::string(buf, r.ptr);
      };
      auto reject = [&](const PlyProperty& prop, double v, const char* why) {
        if (!bad) bad = Error{where() + ": property '" + prop.name + "' value " + shown(v) + " " + why};
      };
      // v if lo <= v <= hi (NaN is not), else lo and an error.
      auto within = [&](const PlyProperty& prop, double v, long lo, long hi) {
        if (!(v >= static_cast<double>(lo) && v <= static_cast<double>(hi))) {
          const std::string why = "is not within " + std::to_string(lo) + " to " + std::to_string(hi);
          reject(prop, v, why.c_str());
        }
        return bad ? static_cast<double>(lo) : v;
      };
      auto colour = [&](const PlyProperty& prop, double v) -> std::uint8_t {
        if (!std::isfinite(v)) {
          reject(prop, v, "is not a finite colour");
          return 0;
        }
        return colour_byte(v, prop.type);
      };
      for (const PlyProperty& prop : e.props) {
        double v = 0;
        auto truncated = [&]() {
          return fail(source, ": data ends in ", e.name, " ", std::to_string(i), " of ",
                      std::to_string(e.count), " (property '",
                      prop.name, "')");
        };
        if (prop.is_list) {
          double count = 0;
          if (!values.next(prop.count_type, count)) return truncated();
          // Each entry takes at least one byte: a count the data cannot hold is an error.
          const double left = static_cast<double>(values.remaining());
          if (!(count >= 0) || count != std::floor(count) || count > left)
            return fail(where(), ": list '", prop.name, "' of ", e.name, " ", std::to_string(i),
                        " announces ", shown(count), " entries: not a whole number, or more than the ",
                        std::to_string(values.remaining()), " bytes left can hold");
          const auto entries = static_cast<std::size_t>(count);
          for (std::size_t k = 0; k < entries; ++k) {
            if (!values.next(prop.type, v)) return truncated();
          }
          continue;
        }
        if (!values.next(prop.type, v)) return truncated();
        if (!is_vertex) continue;
        constexpr double kFloatMax = std::numeric_limits<float>::max();
        switch (prop.role) {
          case FieldRole::kX:
          case FieldRole::kY:
          case FieldRole::kZ:
          case FieldRole::kIntensity:
          case FieldRole::kWeight:
            // Stored as float: a finite value beyond float range would become infinite.
            if (std::isfinite(v) && std::abs(v) > kFloatMax) reject(prop, v, "is beyond float range");
            if (prop.role == FieldRole::kX) p.x() = v;
            else if (prop.role == FieldRole::kY) p.y() = v;
            else if (prop.role == FieldRole::kZ) p.z() = v;
            else if (prop.role == FieldRole::kIntensity) intensity = v;
            else weight = v;
            break;
          case FieldRole::kRed: rgb.r = colour(prop, v); break;
          case FieldRole::kGreen: rgb.g = colour(prop, v); break;
          case FieldRole::kBlue: rgb.b = colour(prop, v); break;
          case FieldRole::kRow: row = within(prop, v, 0, 65535); break;
          case FieldRole::kCol: col = within(prop, v, 0, 65535); break;
          case FieldRole::kTime: time = v; break;
          case FieldRole::kCapture: capture = within(prop, v, 0, 65535); break;
          case FieldRole::kRgbPacked:
            rgb = unpack_rgb(static_cast<std::uint32_t>(within(prop, v, 0, 16777215)));
            break;
          case FieldRole::kIgnored: break;
        }
      }
      if (!is_vertex || !p.allFinite()) continue;  // a point with a non-finite coordinate is dropped
      if (bad) return tl::unexpected(*bad);
      cloud.xyz.emplace_back(p.cast<float>());
      if (has[static_cast<int>(FieldRole::kIntensity)]) cloud.intensity.push_back(static_cast<float>(intensity));
      if (want_rgb) cloud.rgb.push_back(rgb);
      if (has[static_cast<int>(FieldRole::kWeight)]) cloud.weight.push_back(static_cast<float>(weight));
      if (want_grid) {
        cloud.row.push_back(static_cast<std::uint16_t>(row));
        cloud.col.push_back(static_cast<std::uint16_t>(col));
      }
      if (has[static_cast<int>(FieldRole::kTime)]) cloud.time_s.push_back(time);
      if (has[static_cast<int>(FieldRole::kCapture)])
        cloud.capture.push_back(static_cast<std::uint16_t>(capture));
    }
  }
  // Colour without a weight field: the colour is meaningful everywhere.
  if (want_rgb && cloud.weight.empty()) cloud.weight.assign(cloud.size(), 1.0f);
  if (want_grid) {
    if (grid) {
      cloud.grid_rows = grid->first;
      cloud.grid_cols = grid->second;
    } else if (!cloud.empty()) {
      cloud.grid_rows = *std::max_element(cloud.row.begin(), cloud.row.end()) + 1;
      cloud.grid_cols = *std::max_element(cloud.col.begin(), cloud.col.end()) + 1;
    }
  }
  return cloud;
}

Result<void> detail::check_attribute_sizes(const std::string& path, const Cloud& cloud) {
  return check_sizes(path, cloud);
}

}  // namespace lasercam::ws
