// The PCD reader: PCL's PCDReader (ascii, binary, binary_compressed) into a PCLPointCloud2,
// then fields converted by name into a ws::Cloud. The only file of core that includes PCL.
//
// PCL reports its reasons for refusing a file on its console only, so the header is checked
// here first, to give errors that name the line and field; PCL's console is silenced while it
// reads.
#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <vector>

#include "core/cloud_io_detail.hpp"
#include "lasercam/ws/cloud_io.hpp"

namespace lasercam::ws {
namespace {

using detail::FieldRole;

struct PcdHeader {
  std::vector<std::string> fields;
  std::vector<int> sizes;
  std::vector<char> types;
  std::vector<int> counts;
  long long width = -1, height = 1, points = -1;
  std::string data;
  std::size_t data_offset = 0;  // bytes before the data
  std::optional<std::pair<int, int>> grid;
};

// Reads and checks the header, so that errors name the line and the field.
Result<PcdHeader> check_header(const std::string& path, std::uintmax_t file_size) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path, ": cannot open: ", std::strerror(errno));
  PcdHeader h;
  std::string line;
  int line_no = 0;
  std::size_t offset = 0;
  while (std::getline(in, line)) {
    ++line_no;
    offset += line.size() + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string where = path + ":" + std::to_string(line_no);
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key.empty()) continue;
    if (key[0] == '#') {
      if (auto g = detail::parse_grid_comment(line)) h.grid = g;
      continue;
    }
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS" || key == "COLUMNS") {
      std::string f;
      while (words >> f) h.fields.push_back(f);
    } else if (key == "SIZE") {
      int s;
      while (words >> s) {
        if (s != 1 && s != 2 && s != 4 && s != 8) return fail(where, ": SIZE ", std::to_string(s), " is not 1, 2, 4 or 8");
        h.sizes.push_back(s);
      }
    } else if (key == "TYPE") {
      std::string t;
      while (words >> t) {
        if (t != "F" && t != "I" && t != "U") return fail(where, ": TYPE '", t, "' is not F, I or U");
        h.types.push_back(t[0]);
      }
    } else if (key == "COUNT") {
      int c;
      while (words >> c) {
        if (c < 1) return fail(where, ": COUNT must be at least 1");
        h.counts.push_back(c);
      }
    } else if (key == "WIDTH") {
      if (!(words >> h.width) || h.width < 0) return fail(where, ": malformed WIDTH");
    } else if (key == "HEIGHT") {
      if (!(words >> h.height) || h.height < 0) return fail(where, ": malformed HEIGHT");
    } else if (key == "POINTS") {
      if (!(words >> h.points) || h.points < 0) return fail(where, ": malformed POINTS");
    } else if (key == "DATA") {
      words >> h.data;
      if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
        return fail(where, ": unknown DATA '", h.data, "'");
      h.data_offset = offset;
      break;
    } else {
      return fail(where, ": unknown header keyword '", key, "' (not a PCD file?)");
    }
  }
  if (h.data.empty()) return fail(path, ": no DATA line (not a PCD file, or its header is cut short)");
  if (h.fields.empty()) return fail(path, ": no FIELDS line");
  if (h.counts.empty()) h.counts.assign(h.fields.size(), 1);
  if (h.sizes.size() != h.fields.size() || h.types.size() != h.fields.size() ||
      h.counts.size() != h.fields.size())
    return fail(path, ": FIELDS has ", std::to_string(h.fields.size()), " entries but SIZE ",
                std::to_string(h.sizes.size()), ", TYPE ", std::to_string(h.types.size()),
                " and COUNT ", std::to_string(h.counts.size()));
  if (h.width < 0) return fail(path, ": no WIDTH line");
  if (h.points < 0) h.points = h.width * h.height;
  if (h.points != h.width * h.height)
    return fail(path, ": POINTS ", std::to_string(h.points), " is not WIDTH x HEIGHT = ",
                std::to_string(h.width * h.height));
  std::size_t step = 0;
  for (std::size_t i = 0; i < h.fields.size(); ++i)
    step += static_cast<std::size_t>(h.sizes[i]) * static_cast<std::size_t>(h.counts[i]);
  const std::uintmax_t available = file_size > h.data_offset ? file_size - h.data_offset : 0;
  if (h.data == "binary") {
    const std::uintmax_t need = static_cast<std::uintmax_t>(h.points) * step;
    if (available < need)
      return fail(path, ": data cut short: ", std::to_string(available), " bytes of ",
                  std::to_string(need), " for ", std::to_string(h.points), " points");
  } else if (h.data == "binary_compressed") {
    std::uint32_t sizes[2] = {0, 0};
    in.read(reinterpret_cast<char*>(sizes), sizeof(sizes));
    if (!in) return fail(path, ": binary_compressed data cut short before its size words");
    if (available < 8 + static_cast<std::uintmax_t>(sizes[0]))
      return fail(path, ": compressed data cut short: ", std::to_string(available - 8),
                  " bytes of ", std::to_string(sizes[0]));
    if (static_cast<std::uintmax_t>(sizes[1]) != static_cast<std::uintmax_t>(h.points) * step)
      return fail(path, ": uncompressed size ", std::to_string(sizes[1]), " is not ",
                  std::to_string(h.points), " points x ", std::to_string(step), " bytes");
  }
  return h;
}

double read_value(const std::uint8_t* p, std::uint8_t datatype) {
  using F = pcl::PCLPointField;
  auto get = [p](auto v) {
    std::memcpy(&v, p, sizeof(v));
    return static_cast<double>(v);
  };
  switch (datatype) {
    case F::INT8: return get(std::int8_t{});
    case F::UINT8: return get(std::uint8_t{});
    case F::INT16: return get(std::int16_t{});
    case F::UINT16: return get(std::uint16_t{});
    case F::INT32: return get(std::int32_t{});
    case F::UINT32: return get(std::uint32_t{});
    case F::FLOAT32: return get(float{});
    case F::FLOAT64: return get(double{});
    default: return 0.0;
  }
}

std::uint16_t to_u16(double v) {
  return static_cast<std::uint16_t>(std::clamp(std::isfinite(v) ? v : 0.0, 0.0, 65535.0));
}

// Restores PCL's console verbosity on scope exit.
struct QuietPcl {
  pcl::console::VERBOSITY_LEVEL saved = pcl::console::getVerbosityLevel();
  QuietPcl() { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); }
  ~QuietPcl() { pcl::console::setVerbosityLevel(saved); }
  QuietPcl(const QuietPcl&) = delete;
  QuietPcl& operator=(const QuietPcl&) = delete;
};

}  // namespace

Result<Cloud> read_pcd(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t file_size = std::filesystem::file_size(path, ec);
  if (ec) return fail(path, ": cannot read: ", ec.message());
  auto header = check_header(path, file_size);
  if (!header) return tl::unexpected(header.error());

  pcl::PCLPointCloud2 blob;
  {
    QuietPcl quiet;
    pcl::PCDReader reader;
    Eigen::Vector4f origin;
    Eigen::Quaternionf orientation;
    int version = 0;
    const int rc = reader.read(path, blob, origin, orientation, version);
    if (rc < 0)
      return fail(path, ": PCL's PCD reader refused the file (code ", std::to_string(rc),
                  "): malformed ", header->data, " data");
  }

  // Field roles, with their byte offsets and types.
  struct Source {
    FieldRole role;
    std::uint32_t offset;
    std::uint8_t datatype;
    std::string name;
  };
  std::vector<Source> sources;
  bool has[16] = {};
  for (const pcl::PCLPointField& f : blob.fields) {
    const FieldRole role = detail::field_role(f.name);
    if (role == FieldRole::kIgnored) continue;
    if (role == FieldRole::kRgbPacked && f.datatype != pcl::PCLPointField::FLOAT32 &&
        f.datatype != pcl::PCLPointField::UINT32 && f.datatype != pcl::PCLPointField::INT32)
      return fail(path, ": field '", f.name, "' is not 4 bytes (F, U or I) as PCL packs colour");
    if (f.offset + pcl::getFieldSize(f.datatype) > blob.point_step)
      return fail(path, ": field '", f.name, "' lies outside the point");
    sources.push_back({role, f.offset, f.datatype, f.name});
    has[static_cast<int>(role)] = true;
  }
  for (auto [role, name] : {std::pair{FieldRole::kX, "x"}, {FieldRole::kY, "y"}, {FieldRole::kZ, "z"}}) {
    if (!has[static_cast<int>(role)]) return fail(path, ": no field '", name, "'");
  }
  const std::size_t n = static_cast<std::size_t>(blob.width) * blob.height;
  if (blob.data.size() < n * blob.point_step)
    return fail(path, ": data holds ", std::to_string(blob.data.size()), " bytes, need ",
                std::to_string(n * blob.point_step));

  const bool organised = blob.height > 1;
  const bool file_grid = has[static_cast<int>(FieldRole::kRow)] && has[static_cast<int>(FieldRole::kCol)];
  const bool want_grid = file_grid || (organised && blob.width <= 65535 && blob.height <= 65535);
  const bool want_rgb = has[static_cast<int>(FieldRole::kRgbPacked)];

  Cloud cloud;
  cloud.xyz.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = blob.data.data() + i * blob.point_step;
    Eigen::Vector3d xyz(0, 0, 0);
    double intensity = 0, weight = Cloud::kNoColour, row = 0, col = 0, time = 0, capture = 0;
    std::uint32_t packed = 0;
    for (const Source& s : sources) {
      const std::uint8_t* q = p + s.offset;
      switch (s.role) {
        case FieldRole::kX: xyz.x() = read_value(q, s.datatype); break;
        case FieldRole::kY: xyz.y() = read_value(q, s.datatype); break;
        case FieldRole::kZ: xyz.z() = read_value(q, s.datatype); break;
        case FieldRole::kIntensity: intensity = read_value(q, s.datatype); break;
        case FieldRole::kRgbPacked: std::memcpy(&packed, q, 4); break;
        case FieldRole::kWeight: weight = read_value(q, s.datatype); break;
        case FieldRole::kRow: row = read_value(q, s.datatype); break;
        case FieldRole::kCol: col = read_value(q, s.datatype); break;
        case FieldRole::kTime: time = read_value(q, s.datatype); break;
        case FieldRole::kCapture: capture = read_value(q, s.datatype); break;
        default: break;  // red/green/blue are PLY names; a PCD packs colour in rgb
      }
    }
    if (!xyz.allFinite()) continue;  // organised clouds mark missing points with NaN
    cloud.xyz.emplace_back(xyz.cast<float>());
    if (has[static_cast<int>(FieldRole::kIntensity)]) cloud.intensity.push_back(static_cast<float>(intensity));
    if (want_rgb) cloud.rgb.push_back(unpack_rgb(packed));
    if (has[static_cast<int>(FieldRole::kWeight)]) cloud.weight.push_back(static_cast<float>(weight));
    if (want_grid) {
      if (file_grid) {
        cloud.row.push_back(to_u16(row));
        cloud.col.push_back(to_u16(col));
      } else {
        cloud.row.push_back(static_cast<std::uint16_t>(i / blob.width));
        cloud.col.push_back(static_cast<std::uint16_t>(i % blob.width));
      }
    }
    if (has[static_cast<int>(FieldRole::kTime)]) cloud.time_s.push_back(time);
    if (has[static_cast<int>(FieldRole::kCapture)]) cloud.capture.push_back(to_u16(capture));
  }
  if (want_rgb && cloud.weight.empty()) cloud.weight.assign(cloud.size(), 1.0f);
  if (want_grid) {
    if (header->grid) {
      cloud.grid_rows = header->grid->first;
      cloud.grid_cols = header->grid->second;
    } else if (!file_grid) {
      cloud.grid_rows = static_cast<int>(blob.height);
      cloud.grid_cols = static_cast<int>(blob.width);
    } else if (!cloud.empty()) {
      cloud.grid_rows = *std::max_element(cloud.row.begin(), cloud.row.end()) + 1;
      cloud.grid_cols = *std::max_element(cloud.col.begin(), cloud.col.end()) + 1;
    }
  }
  return cloud;
}

}  // namespace lasercam::ws
