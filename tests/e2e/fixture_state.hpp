// What a real-chain fixture left in its folder (tests/e2e/run_chain.sh): either a log, or,
// when the fixture skipped, only a file SKIPPED with its reason (the previous log removed).
// A test that needs the log skips with that reason; it never runs on an older log.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace e2e {

struct FixtureState {
  bool have_log = false;
  std::string why_not;  // the fixture's own reason when it skipped, else what is missing
};

inline FixtureState fixture_state(const std::filesystem::path& dir, const std::string& fixture) {
  FixtureState s;
  std::ifstream skipped(dir / "SKIPPED");
  if (skipped) {
    std::ostringstream why;
    why << skipped.rdbuf();
    std::string text = why.str();
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    s.why_not = "fixture " + fixture + " skipped: " + text;
    return s;
  }
  if (!std::filesystem::exists(dir / "lasercam.lcmlog")) {
    s.why_not = "no log at " + (dir / "lasercam.lcmlog").string() + " (fixture " + fixture + " not run)";
    return s;
  }
  s.have_log = true;
  return s;
}

}  // namespace e2e
