// A scratch folder of the test's own, made by mkdtemp under the temp directory: two test runs
// on one machine (the release and the sanitizer build, a developer's run and CI's) never
// write into each other's files, as they did with fixed names under /tmp.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace lasercam::test {

// A new, empty folder `lasercam-NAME-XXXXXX`; callers that need the same folder twice keep it.
inline std::filesystem::path scratch_dir(const std::string& name) {
  std::string tmpl = (std::filesystem::temp_directory_path() / ("lasercam-" + name + "-XXXXXX")).string();
  if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed for " + tmpl);
  return tmpl;
}

}  // namespace lasercam::test
