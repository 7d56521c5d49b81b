// Writes the log fuzzer's seed corpus: small synthetic logs (intact, cut short, with
// garbage), so that fuzzing starts from well-formed events of every lasercam channel.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "synthetic_log.hpp"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  namespace fs = std::filesystem;
  const fs::path dir = argv[1];
  fs::create_directories(dir);
  lasercam::testing::SynthConfig cfg;
  cfg.rig = lasercam::testing::make_rig();
  cfg.rig.fov_deg = 100;
  cfg.rig.resolution_cdeg = 100;  // 101 beams: small events
  cfg.tilt_lo_rad = -0.05;
  cfg.tilt_hi_rad = 0.05;
  cfg.tilt_speed_rad_s = 1.0;
  cfg.dwell_s = 0.05;
  cfg.tilt_rate_hz = 50;
  cfg.sweeps = 1;
  const auto log = lasercam::testing::make_synthetic(cfg);
  const std::string intact = (dir / "intact.lcmlog").string();
  lasercam::testing::write_log(log, intact);
  std::ifstream in(intact, std::ios::binary);
  const std::vector<char> b{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  auto put = [&](const std::string& name, const std::vector<char>& bytes) {
    std::ofstream out(dir / name, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  };
  put("cut.lcmlog", std::vector<char>(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(b.size() * 2 / 3)));
  std::vector<char> junk = b;
  junk.insert(junk.begin() + static_cast<std::ptrdiff_t>(b.size() / 2), 64, '\x5a');
  put("junk.lcmlog", junk);
  return 0;
}
