// `lasercam formats`: what the tool reads and writes, for users wiring it into their own
// pipelines.
#include <iostream>

#include "commands.hpp"

namespace lasercam::app {
namespace {

const Registration reg{{
    "formats",
    "List the file formats lasercam reads and writes",
    [](CLI::App&) {},
    [](const GlobalOptions&) {
      std::cout << "reads:  lcm-logger logs (lasercam LCM types), PCD (ascii, binary,\n"
                   "        binary_compressed), PLY (ascii, binary), calibration YAML\n"
                   "writes: PCD (binary), PLY (binary), calibration YAML (OpenCV\n"
                   "        FileStorage), TUM trajectories, PNG images, JSON, HTML\n";
      return exit_code::kOk;
    },
}};

}  // namespace
}  // namespace lasercam::app
