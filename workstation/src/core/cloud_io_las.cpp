// LAS files without libLAS or PDAL (ASPRS LAS 1.4 R15): the writer (LAS 1.4, point data
// record format 7) and the reader (LAS 1.0-1.4, formats 0-10). What goes into which field,
// and what a reader gets back, is in lasercam/ws/cloud_io.hpp.
//
// All LAS data is little endian, as is every host this builds for (static_assert below).
#include <algorithm>
#include <array>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "core/cloud_io_detail.hpp"
#include "lasercam/ws/cloud_io.hpp"

namespace lasercam::ws {
namespace {

static_assert(std::endian::native == std::endian::little, "LAS is little endian, as this host must be");

constexpr double kScale_m = 0.001;  // every axis: one count is a millimetre
constexpr std::uint8_t kWrittenFormat = 7;
constexpr std::size_t kFormat7Size = 36;
constexpr std::uint16_t kHeaderSize14 = 375;
constexpr std::size_t kVlrHeaderSize = 54;
constexpr std::size_t kExtraBytesDescriptorSize = 192;
constexpr double kIntensityScale = 256.0;  // LAS intensity = 256 x ours (8 fractional bits)
constexpr double kColourScale = 257.0;     // 8-bit 0..255 -> 16-bit 0..65535
constexpr std::uint16_t kWktBit = 1u << 4;  // global encoding: CRS as WKT (required, formats 6-10)
constexpr std::string_view kOurUserId = "lasercam";
constexpr std::uint16_t kOurRecordId = 1;
constexpr std::string_view kFieldsKey = "lasercam fields";

std::string num(std::uint64_t v) { return std::to_string(v); }

// ---- bytes ------------------------------------------------------------------------------

class ByteWriter {
 public:
  template <typename T>
  void put(T v) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    bytes_.insert(bytes_.end(), b, b + sizeof(T));
  }
  // A fixed-width text field, zero padded (the specification's char[n]).
  void text(std::string_view s, std::size_t width) {
    const std::size_t n = std::min(s.size(), width);
    bytes_.insert(bytes_.end(), s.begin(), s.begin() + static_cast<std::ptrdiff_t>(n));
    bytes_.insert(bytes_.end(), width - n, 0);
  }
  void zeros(std::size_t n) { bytes_.insert(bytes_.end(), n, 0); }
  void append(const std::vector<unsigned char>& b) { bytes_.insert(bytes_.end(), b.begin(), b.end()); }
  [[nodiscard]] std::size_t size() const { return bytes_.size(); }
  [[nodiscard]] const std::vector<unsigned char>& bytes() const { return bytes_; }

 private:
  std::vector<unsigned char> bytes_;
};

template <typename T>
T get(const unsigned char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

// A char[n] field up to its first NUL.
std::string get_text(const unsigned char* p, std::size_t width) {
  const auto* c = reinterpret_cast<const char*>(p);
  return std::string(c, strnlen(c, width));
}

// ---- point formats ------------------------------------------------------------------------

// Where the fields we use sit in a record of each point data record format (spec tables
// "Point Data Record Format 0" .. "10"); formats 4, 5, 9 and 10 add waveform packet fields
// after the ones of 1, 3, 6 and 8, which this reader skips.
struct PointLayout {
  std::size_t size;     // bytes of the format's own fields (extra bytes follow)
  int gps_time;         // byte offset of GPS time (double), -1 if the format has none
  int rgb;              // byte offset of R G B (3 x uint16), -1 if none
  int point_source_id;  // byte offset of point source ID (uint16)
};

std::optional<PointLayout> layout_of(int format) {
  switch (format) {
    case 0: return PointLayout{20, -1, -1, 18};
    case 1: return PointLayout{28, 20, -1, 18};
    case 2: return PointLayout{26, -1, 20, 18};
    case 3: return PointLayout{34, 20, 28, 18};
    case 4: return PointLayout{57, 20, -1, 18};
    case 5: return PointLayout{63, 20, 28, 18};
    case 6: return PointLayout{30, 22, -1, 20};
    case 7: return PointLayout{36, 22, 30, 20};
    case 8: return PointLayout{38, 22, 30, 20};
    case 9: return PointLayout{59, 22, -1, 20};
    case 10: return PointLayout{67, 22, 30, 20};
    default: return std::nullopt;
  }
}

// ---- extra bytes (spec: "Extra Bytes" VLR, LASF_Spec record 4) ------------------------------

// data_type 1..10: u8 i8 u16 i16 u32 i32 u64 i64 f32 f64.
std::size_t extra_type_size(int type) {
  static constexpr std::array<std::size_t, 11> kSize = {0, 1, 1, 2, 2, 4, 4, 8, 8, 4, 8};
  return type >= 1 && type <= 10 ? kSize[static_cast<std::size_t>(type)] : 0;
}

double load_extra(const unsigned char* p, int type) {
  switch (type) {
    case 1: return get<std::uint8_t>(p);
    case 2: return get<std::int8_t>(p);
    case 3: return get<std::uint16_t>(p);
    case 4: return get<std::int16_t>(p);
    case 5: return get<std::uint32_t>(p);
    case 6: return get<std::int32_t>(p);
    case 7: return static_cast<double>(get<std::uint64_t>(p));
    case 8: return static_cast<double>(get<std::int64_t>(p));
    case 9: return get<float>(p);
    case 10: return get<double>(p);
    default: return 0.0;
  }
}

struct ExtraField {
  std::string name;
  int type = 0;              // 1..10 when usable as a value
  std::size_t offset = 0;    // from the start of the record
  double scale = 1.0, add = 0.0;
};

// One descriptor of ours: name, data_type, no options (values are stored as they are).
void put_descriptor(ByteWriter& w, std::string_view name, std::uint8_t type, std::string_view what) {
  w.zeros(2);  // reserved
  w.put<std::uint8_t>(type);
  w.put<std::uint8_t>(0);  // options: no no_data, min, max, scale or offset
  w.text(name, 32);
  w.zeros(4 + 8 + 16 + 8 + 16 + 8 + 16 + 8 + 16 + 8 + 16);  // unused .. deprecated5
  w.text(what, 32);
}

void put_vlr(ByteWriter& w, std::string_view user_id, std::uint16_t record_id,
             std::string_view description, const std::vector<unsigned char>& payload) {
  w.put<std::uint16_t>(0);  // reserved
  w.text(user_id, 16);
  w.put<std::uint16_t>(record_id);
  w.put<std::uint16_t>(static_cast<std::uint16_t>(payload.size()));
  w.text(description, 32);
  w.append(payload);
}

std::uint16_t las_intensity(float v) {
  if (!std::isfinite(v)) return 0;
  return static_cast<std::uint16_t>(std::clamp(std::lround(kIntensityScale * v), 0L, 65535L));
}

// ---- reading helpers ------------------------------------------------------------------------

// The "lasercam" VLR's text: the grid line and the fields line.
struct OurRecord {
  std::optional<std::pair<int, int>> grid;
  std::vector<std::string> fields;
};

OurRecord parse_our_record(const std::string& text) {
  OurRecord r;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    if (auto g = detail::parse_grid_comment(line)) r.grid = g;
    if (line.rfind(kFieldsKey, 0) == 0) {
      std::istringstream words(line.substr(kFieldsKey.size()));
      std::string f;
      while (words >> f) r.fields.push_back(f);
    }
  }
  return r;
}

Result<std::vector<ExtraField>> parse_extra_bytes(const std::string& path, const unsigned char* p,
                                                  std::size_t length, std::size_t first_offset,
                                                  std::size_t extra_bytes) {
  if (length % kExtraBytesDescriptorSize != 0)
    return fail(path, ": Extra Bytes VLR: length ", num(length), " is not a multiple of ",
                num(kExtraBytesDescriptorSize), " bytes");
  std::vector<ExtraField> fields;
  std::size_t at = first_offset;
  for (std::size_t k = 0; k < length / kExtraBytesDescriptorSize; ++k) {
    const unsigned char* d = p + k * kExtraBytesDescriptorSize;
    ExtraField f;
    const int type = d[2];
    const int options = d[3];
    f.name = get_text(d + 4, 32);
    f.offset = at;
    std::size_t size = 0;
    if (type == 0) {
      size = static_cast<std::size_t>(options);  // undocumented bytes: their count
    } else if (type <= 10) {
      size = extra_type_size(type);
      f.type = type;
      if (options & (1 << 3)) f.scale = get<double>(d + 112);
      if (options & (1 << 4)) f.add = get<double>(d + 136);
    } else if (type <= 30) {  // deprecated 2- and 3-member arrays of types 1..10
      size = extra_type_size((type - 1) % 10 + 1) * static_cast<std::size_t>((type - 1) / 10 + 1);
    } else {
      return fail(path, ": Extra Bytes VLR: field '", f.name, "' has data_type ", num(static_cast<std::uint64_t>(type)),
                  " (reserved; 0 to 30 are defined)");
    }
    at += size;
    fields.push_back(std::move(f));
  }
  if (at - first_offset > extra_bytes)
    return fail(path, ": Extra Bytes VLR describes ", num(at - first_offset),
                " bytes per point, but the records have only ", num(extra_bytes), " extra bytes");
  return fields;
}

}  // namespace

Result<void> write_las(const std::string& path, const Cloud& cloud) {
  if (auto r = detail::check_attribute_sizes(path, cloud); !r) return r;
  const std::size_t n = cloud.size();

  // Offsets: the floor of each axis' minimum, so every coordinate is a count >= 0.
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = cloud.xyz[i].cast<double>();
    if (!p.allFinite())
      return fail(path, ": cannot write LAS: point ", num(i), " has a non-finite coordinate");
    lo = i == 0 ? p : lo.cwiseMin(p);
    hi = i == 0 ? p : hi.cwiseMax(p);
  }
  const Eigen::Vector3d offset = lo.array().floor();
  const char* axis_name[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    if ((hi[a] - offset[a]) / kScale_m > static_cast<double>(std::numeric_limits<std::int32_t>::max()))
      return fail(path, ": cannot write LAS: the cloud spans ", std::to_string(hi[a] - lo[a]), " m in ",
                  axis_name[a], ", beyond the 2147483.647 m that int32 millimetres hold");
  }

  // Which attributes travel, and the extra bytes after format 7's 36.
  const bool weight = !cloud.weight.empty();
  const bool grid = cloud.has_grid();
  std::string fields_line(kFieldsKey);
  if (cloud.has_intensity()) fields_line += " intensity";
  if (!cloud.rgb.empty()) fields_line += " rgb";
  if (cloud.has_time()) fields_line += " time";
  if (cloud.has_capture()) fields_line += " capture";
  std::string our_text;
  if (cloud.grid_rows > 0 && cloud.grid_cols > 0)
    our_text += "lasercam grid " + std::to_string(cloud.grid_rows) + " " + std::to_string(cloud.grid_cols) + "\n";
  our_text += fields_line + "\n";
  const std::vector<unsigned char> our_payload(our_text.begin(), our_text.end());
  ByteWriter descriptors;
  std::size_t extra = 0;
  if (weight) {
    put_descriptor(descriptors, "weight", 9, "colour weight; -1: no colour");
    extra += 4;
  }
  if (grid) {
    put_descriptor(descriptors, "row", 3, "sweep grid: scan index");
    put_descriptor(descriptors, "col", 3, "sweep grid: beam index");
    extra += 4;
  }
  const std::size_t record = kFormat7Size + extra;
  const std::uint32_t n_vlrs = descriptors.size() > 0 ? 2 : 1;
  const std::size_t vlr_bytes = kVlrHeaderSize + our_payload.size() +
                                (descriptors.size() > 0 ? kVlrHeaderSize + descriptors.size() : 0);

  // Points first, so that the header's bounds are those of the stored (rounded) coordinates.
  std::vector<unsigned char> points(record * n);
  Eigen::Vector3d qlo = Eigen::Vector3d::Zero(), qhi = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    unsigned char* p = points.data() + i * record;
    const Eigen::Vector3d xyz = cloud.xyz[i].cast<double>();
    Eigen::Vector3d stored;
    for (int a = 0; a < 3; ++a) {
      const auto count = static_cast<std::int32_t>(std::llround((xyz[a] - offset[a]) / kScale_m));
      std::memcpy(p + 4 * a, &count, 4);
      stored[a] = count * kScale_m + offset[a];
    }
    qlo = i == 0 ? stored : qlo.cwiseMin(stored);
    qhi = i == 0 ? stored : qhi.cwiseMax(stored);
    const std::uint16_t intensity = cloud.has_intensity() ? las_intensity(cloud.intensity[i]) : 0;
    std::memcpy(p + 12, &intensity, 2);
    p[14] = 0x11;  // return number 1 (bits 0-3) of 1 (bits 4-7)
    // 15 flags, 16 classification, 17 user data, 18-19 scan angle: 0
    const std::uint16_t source = cloud.has_capture() ? cloud.capture[i] : 0;
    std::memcpy(p + 20, &source, 2);
    const double t = cloud.has_time() ? cloud.time_s[i] : 0.0;
    std::memcpy(p + 22, &t, 8);
    // Colour where the point has one (all points when the cloud has colour but no weights).
    if (!cloud.rgb.empty() && (cloud.weight.empty() || cloud.weight[i] >= 0.0f)) {
      const Rgb c = cloud.rgb[i];
      const std::uint16_t rgb[3] = {static_cast<std::uint16_t>(c.r * kColourScale),
                                    static_cast<std::uint16_t>(c.g * kColourScale),
                                    static_cast<std::uint16_t>(c.b * kColourScale)};
      std::memcpy(p + 30, rgb, 6);
    }
    std::size_t at = kFormat7Size;
    if (weight) {
      std::memcpy(p + at, &cloud.weight[i], 4);
      at += 4;
    }
    if (grid) {
      std::memcpy(p + at, &cloud.row[i], 2);
      std::memcpy(p + at + 2, &cloud.col[i], 2);
    }
  }

  // Public header block, LAS 1.4 (375 bytes).
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  ByteWriter h;
  h.text("LASF", 4);
  h.put<std::uint16_t>(0);        // file source ID: not assigned
  h.put<std::uint16_t>(kWktBit);  // global encoding: GPS time type 0 (week time), WKT
  h.zeros(16);                    // project GUID
  h.put<std::uint8_t>(1);
  h.put<std::uint8_t>(4);
  h.text("OTHER", 32);  // system identifier: not an airborne system
  h.text("lasercam", 32);
  h.put<std::uint16_t>(static_cast<std::uint16_t>(utc.tm_yday + 1));
  h.put<std::uint16_t>(static_cast<std::uint16_t>(utc.tm_year + 1900));
  h.put<std::uint16_t>(kHeaderSize14);
  h.put<std::uint32_t>(static_cast<std::uint32_t>(kHeaderSize14 + vlr_bytes));
  h.put<std::uint32_t>(n_vlrs);
  h.put<std::uint8_t>(kWrittenFormat);
  h.put<std::uint16_t>(static_cast<std::uint16_t>(record));
  h.put<std::uint32_t>(0);  // legacy number of points: 0 for formats 6-10
  h.zeros(5 * 4);           // legacy points by return
  for (int a = 0; a < 3; ++a) h.put<double>(kScale_m);
  for (int a = 0; a < 3; ++a) h.put<double>(offset[a]);
  for (int a = 0; a < 3; ++a) {
    h.put<double>(qhi[a]);
    h.put<double>(qlo[a]);
  }
  h.put<std::uint64_t>(0);  // start of waveform data packet record
  h.put<std::uint64_t>(0);  // start of first EVLR
  h.put<std::uint32_t>(0);  // number of EVLRs
  h.put<std::uint64_t>(n);  // number of point records
  h.put<std::uint64_t>(n);  // points by return: all are return 1
  h.zeros(14 * 8);
  put_vlr(h, kOurUserId, kOurRecordId, "lasercam attributes", our_payload);
  if (descriptors.size() > 0) put_vlr(h, "LASF_Spec", 4, "Extra Bytes", descriptors.bytes());

  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return fail(path, ": cannot open for writing: ", std::strerror(errno));
  out.write(reinterpret_cast<const char*>(h.bytes().data()), static_cast<std::streamsize>(h.size()));
  out.write(reinterpret_cast<const char*>(points.data()), static_cast<std::streamsize>(points.size()));
  out.flush();
  if (!out) return fail(path, ": write failed: ", std::strerror(errno));
  return ok();
}

Result<Cloud> read_las(const std::string& path) {
  std::error_code ec;
  const std::uintmax_t file_size = std::filesystem::file_size(path, ec);
  if (ec) return fail(path, ": cannot read: ", ec.message());
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path, ": cannot open: ", std::strerror(errno));
  std::vector<unsigned char> data(static_cast<std::size_t>(file_size));
  in.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(data.size()));
  if (!in) return fail(path, ": read failed");
  const std::size_t size = data.size();
  const unsigned char* d = data.data();

  // Public header block.
  if (size < 4 || std::memcmp(d, "LASF", 4) != 0)
    return fail(path, ": not a LAS file (file signature is not 'LASF')");
  if (size < 227)
    return fail(path, ": header cut short: the file has ", num(size),
                " bytes, a LAS header at least 227");
  const int major = d[24], minor = d[25];
  if (major != 1 || minor > 4)
    return fail(path, ": version ", std::to_string(major), ".", std::to_string(minor),
                " is not supported (LAS 1.0 to 1.4)");
  const std::size_t header_size = get<std::uint16_t>(d + 94);
  const std::size_t header_need = minor >= 4 ? 375 : minor == 3 ? 235 : 227;
  if (header_size < header_need)
    return fail(path, ": header size ", num(header_size), " is less than LAS 1.", std::to_string(minor), "'s ",
                num(header_need), " bytes");
  if (header_size > size)
    return fail(path, ": header size ", num(header_size), " is beyond the file's ", num(size), " bytes");
  const std::size_t point_offset = get<std::uint32_t>(d + 96);
  const std::size_t n_vlrs = get<std::uint32_t>(d + 100);
  const int format_byte = d[104];
  if (format_byte & 0xC0)
    return fail(path, ": point data record format byte ", std::to_string(format_byte),
                " has bit 7/6 set: the points are LAZ-compressed, which is not supported (decompress "
                "with laszip first)");
  const auto layout = layout_of(format_byte);
  if (!layout)
    return fail(path, ": point data record format ", std::to_string(format_byte), " is not supported (0 to 10)");
  const std::size_t record = get<std::uint16_t>(d + 105);
  if (record < layout->size)
    return fail(path, ": point data record length ", num(record), " is less than format ",
                std::to_string(format_byte), "'s ", num(layout->size), " bytes");
  std::uint64_t n = get<std::uint32_t>(d + 107);  // legacy number of point records
  if (minor >= 4) {
    const std::uint64_t n14 = get<std::uint64_t>(d + 247);
    if (n14 != 0 || format_byte >= 6) n = n14;
  }
  double scale[3], offset[3];
  const char* axis_name[3] = {"X", "Y", "Z"};
  for (int a = 0; a < 3; ++a) {
    scale[a] = get<double>(d + 131 + 8 * a);
    offset[a] = get<double>(d + 155 + 8 * a);
    if (!std::isfinite(scale[a]) || scale[a] == 0.0)
      return fail(path, ": ", axis_name[a], " scale factor ", std::to_string(scale[a]),
                  " is not a finite non-zero number");
    if (!std::isfinite(offset[a]))
      return fail(path, ": ", axis_name[a], " offset is not a finite number");
    // Every int32 count must land inside float range (the cloud's coordinates are floats).
    if (std::abs(scale[a]) * 2147483648.0 + std::abs(offset[a]) > 1e38)
      return fail(path, ": ", axis_name[a], " scale factor ", std::to_string(scale[a]), " and offset ",
                  std::to_string(offset[a]), " put coordinates beyond float range");
  }
  if (point_offset < header_size || point_offset > size)
    return fail(path, ": offset to point data ", num(point_offset), " is outside the file (header ",
                num(header_size), " bytes, file ", num(size), " bytes)");
  if (n > (size - point_offset) / record)
    return fail(path, ": header announces ", num(n), " point records of ", num(record), " bytes from byte ",
                num(point_offset), ", but the file has only ", num(size - point_offset),
                " bytes of point data (cut short?)");

  // Variable length records: ours, the Extra Bytes descriptors; the rest is skipped.
  std::optional<OurRecord> ours;
  std::vector<ExtraField> extras;
  std::size_t pos = header_size;
  for (std::size_t k = 0; k < n_vlrs; ++k) {
    if (pos + kVlrHeaderSize > point_offset)
      return fail(path, ": variable length record ", num(k + 1), " of ", num(n_vlrs),
                  " runs past the offset to point data (", num(point_offset), ")");
    const std::string user_id = get_text(d + pos + 2, 16);
    const std::uint16_t record_id = get<std::uint16_t>(d + pos + 18);
    const std::size_t length = get<std::uint16_t>(d + pos + 20);
    const unsigned char* payload = d + pos + kVlrHeaderSize;
    if (pos + kVlrHeaderSize + length > point_offset)
      return fail(path, ": variable length record ", num(k + 1), " of ", num(n_vlrs), " ('", user_id,
                  "' ", num(record_id), ", ", num(length), " bytes) runs past the offset to point data (",
                  num(point_offset), ")");
    if (user_id == "laszip encoded")
      return fail(path, ": a 'laszip encoded' record: the points are LAZ-compressed, which is not supported "
                  "(decompress with laszip first)");
    if (user_id == "LASF_Spec" && record_id == 4) {
      auto e = parse_extra_bytes(path, payload, length, layout->size, record - layout->size);
      if (!e) return tl::unexpected(e.error());
      extras = std::move(*e);
    }
    if (user_id == kOurUserId && record_id == kOurRecordId)
      ours = parse_our_record(std::string(reinterpret_cast<const char*>(payload), length));
    pos += kVlrHeaderSize + length;
  }

  // Which fields feed the cloud.
  auto listed = [&](std::string_view f) {
    return std::find(ours->fields.begin(), ours->fields.end(), f) != ours->fields.end();
  };
  const bool use_intensity = !ours || listed("intensity");
  const bool use_time = layout->gps_time >= 0 && (!ours || listed("time"));
  const bool use_rgb = layout->rgb >= 0 && (!ours || listed("rgb"));
  const bool use_capture = ours && listed("capture");
  const ExtraField* weight = nullptr;
  const ExtraField* row = nullptr;
  const ExtraField* col = nullptr;
  for (const ExtraField& f : extras) {
    if (f.type == 0) continue;
    if (f.name == "weight") weight = &f;
    if (f.name == "row") row = &f;
    if (f.name == "col") col = &f;
  }
  const bool use_grid = row != nullptr && col != nullptr;
  if (!use_rgb) weight = nullptr;  // a weight means nothing without a colour

  Cloud cloud;
  cloud.xyz.resize(n);
  if (use_intensity) cloud.intensity.resize(n);
  if (use_time) cloud.time_s.resize(n);
  if (use_rgb) {
    cloud.rgb.resize(n);
    cloud.weight.assign(n, 1.0f);
  }
  if (use_capture) cloud.capture.resize(n);
  if (use_grid) {
    cloud.row.resize(n);
    cloud.col.resize(n);
  }
  auto colour = [](std::uint16_t v) {
    return static_cast<std::uint8_t>(std::clamp(std::lround(v / kColourScale), 0L, 255L));
  };
  auto extra_value = [](const unsigned char* p, const ExtraField& f) {
    return load_extra(p + f.offset, f.type) * f.scale + f.add;
  };
  auto to_u16 = [](double v) {
    return static_cast<std::uint16_t>(std::clamp(std::isfinite(v) ? std::round(v) : 0.0, 0.0, 65535.0));
  };
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char* p = d + point_offset + i * record;
    for (int a = 0; a < 3; ++a)
      cloud.xyz[i][a] = static_cast<float>(get<std::int32_t>(p + 4 * a) * scale[a] + offset[a]);
    if (use_intensity) cloud.intensity[i] = static_cast<float>(get<std::uint16_t>(p + 12) / kIntensityScale);
    if (use_time) cloud.time_s[i] = get<double>(p + layout->gps_time);
    if (use_rgb) {
      const unsigned char* c = p + layout->rgb;
      cloud.rgb[i] = Rgb{colour(get<std::uint16_t>(c)), colour(get<std::uint16_t>(c + 2)),
                         colour(get<std::uint16_t>(c + 4))};
      if (weight != nullptr) cloud.weight[i] = static_cast<float>(extra_value(p, *weight));
    }
    if (use_capture) cloud.capture[i] = get<std::uint16_t>(p + layout->point_source_id);
    if (use_grid) {
      cloud.row[i] = to_u16(extra_value(p, *row));
      cloud.col[i] = to_u16(extra_value(p, *col));
    }
  }
  if (use_grid) {
    if (ours && ours->grid) {
      cloud.grid_rows = ours->grid->first;
      cloud.grid_cols = ours->grid->second;
    } else if (!cloud.empty()) {
      cloud.grid_rows = *std::max_element(cloud.row.begin(), cloud.row.end()) + 1;
      cloud.grid_cols = *std::max_element(cloud.col.begin(), cloud.col.end()) + 1;
    }
  }
  return cloud;
}

}  // namespace lasercam::ws
