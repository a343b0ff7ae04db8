// The rooms' dependency rule (docs/architecture.md, "Rooms and layers"), read from the
// sources: every `#include "cemrrl/..."` must name a header that exactly one room owns, and
// that room must be one the including room may use. CMake's per-target include folders make
// most wrong includes fail to compile; this catches the rest (a header reached through a
// PUBLIC dependency of a dependency) and keeps the table below the one statement of the rule.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

// Source folder → room, longest prefix first.
const std::vector<std::pair<std::string, std::string>>& Rooms() {
  static const std::vector<std::pair<std::string, std::string>> kRooms = {
      {"deploy/policy/sim", "policy_sim"},
      {"deploy/policy/example", "policy_example"},
      {"deploy/policy", "policy"},
      {"deploy/src", "cli"},
      {"base/logging", "logging"},
      {"idl/proto", "idl_proto"},
      {"idl/dds", "idl_dds"},
      {"idl/bridge", "idl_bridge"},
      {"base", "base"},
      {"sim", "sim"},
      {"nn", "nn"},
      {"planner", "planner"},
      {"replay", "replay"},
      {"actor", "actor"},
      {"learner", "learner"},
      {"run", "run"},
  };
  return kRooms;
}

// Which rooms each room may include (itself always). Data flows actor -> intrinsic learner ->
// actor-critic learner -> actors through run/, never between actor/ and learner/ directly.
const std::map<std::string, std::set<std::string>>& Allowed() {
  static const std::map<std::string, std::set<std::string>> kAllowed = {
      {"base", {}},
      {"logging", {"base"}},
      {"sim", {"base"}},
      {"nn", {"base"}},
      {"planner", {"base", "sim"}},
      {"replay", {"base", "nn"}},
      {"idl_proto", {"base"}},
      {"idl_dds", {"base"}},
      {"idl_bridge", {"base", "nn", "idl_dds"}},
      {"actor", {"base", "sim", "nn"}},
      {"learner", {"base", "logging", "sim", "nn", "planner", "replay", "idl_proto"}},
      {"policy", {"base"}},
      {"policy_sim", {"base", "sim", "policy"}},
      {"policy_example", {"base", "sim", "policy", "policy_sim"}},
      {"run", {"base", "logging", "sim", "nn", "planner", "replay", "idl_proto", "idl_dds",
               "idl_bridge", "actor", "learner", "policy", "policy_sim"}},
      {"cli", {"base", "logging", "sim", "nn", "planner", "replay", "idl_proto", "idl_dds",
               "idl_bridge", "actor", "learner", "policy", "policy_sim", "run"}},
  };
  return kAllowed;
}

std::string RoomOf(const std::string& relative_path) {
  for (const auto& [prefix, room] : Rooms()) {
    if (relative_path.rfind(prefix + "/", 0) == 0) return room;
  }
  return "";
}

// "cemrrl/x/y.h" → the rooms whose include folders hold it (generated headers by name).
std::map<std::string, std::set<std::string>> HeaderOwners(const fs::path& root) {
  std::map<std::string, std::set<std::string>> owners;
  for (const auto& [prefix, room] : Rooms()) {
    const fs::path dir = root / prefix;
    if (!fs::exists(dir)) continue;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      if (!e.is_regular_file() || e.path().extension() != ".h") continue;
      const std::string rel = fs::relative(e.path(), root).string();
      if (RoomOf(rel) != room) continue;  // a longer prefix's room owns it
      const size_t at = rel.find("/include/cemrrl/");
      if (at == std::string::npos) continue;  // private header
      owners[rel.substr(at + std::string("/include/").size())].insert(room);
    }
  }
  return owners;
}

std::string GeneratedOwner(const std::string& header) {
  if (header.rfind("cemrrl/proto/", 0) == 0) return "idl_proto";  // protoc
  if (header == "cemrrl/run/version.h") return "run";            // configure_file
  return "";
}

struct Violation {
  std::string file, header, why;
};

// Every problem with `header` included from `room` (at most one).
std::optional<std::string> Check(const std::string& room, const std::string& header,
                                 const std::map<std::string, std::set<std::string>>& owners) {
  std::string owner = GeneratedOwner(header);
  if (owner.empty()) {
    const auto it = owners.find(header);
    if (it == owners.end()) return "no room's include folder holds it";
    if (it->second.size() > 1) return "more than one room's include folder holds it";
    owner = *it->second.begin();
  }
  if (owner == room || Allowed().at(room).count(owner) > 0) return std::nullopt;
  return "room '" + room + "' may not include room '" + owner + "'";
}

std::vector<Violation> Scan(const fs::path& root) {
  const auto owners = HeaderOwners(root);
  static const std::regex kInclude(R"re(^\s*#\s*include\s+"(cemrrl/[^"]+)")re");
  std::vector<Violation> found;
  for (const auto& [prefix, room] : Rooms()) {
    const fs::path dir = root / prefix;
    if (!fs::exists(dir)) continue;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      const std::string ext = e.path().extension().string();
      if (!e.is_regular_file() || (ext != ".h" && ext != ".cc" && ext != ".in")) continue;
      const std::string rel = fs::relative(e.path(), root).string();
      if (RoomOf(rel) != room) continue;
      std::ifstream in(e.path());
      std::string line;
      int n = 0;
      while (std::getline(in, line)) {
        ++n;
        std::smatch m;
        if (!std::regex_search(line, m, kInclude)) continue;
        if (auto why = Check(room, m[1].str(), owners)) {
          found.push_back({rel + ":" + std::to_string(n), m[1].str(), *why});
        }
      }
    }
  }
  return found;
}

TEST(Layering, EveryIncludeRunsDownTheLayers) {
  const std::vector<Violation> found = Scan(CEMRRL_SOURCE_DIR);
  for (const Violation& v : found) {
    ADD_FAILURE() << v.file << ": #include \"" << v.header << "\": " << v.why;
  }
  EXPECT_TRUE(found.empty());
}

TEST(Layering, EveryRoomHasSources) {
  // A renamed folder would silently drop out of the scan above.
  for (const auto& [prefix, room] : Rooms()) {
    EXPECT_TRUE(fs::is_directory(fs::path(CEMRRL_SOURCE_DIR) / prefix)) << prefix;
  }
}

TEST(Layering, TheRuleRefusesWhatItShould) {
  const auto owners = HeaderOwners(CEMRRL_SOURCE_DIR);
  // Upward and sideways includes that the architecture forbids.
  EXPECT_TRUE(Check("learner", "cemrrl/run/inproc.h", owners));
  EXPECT_TRUE(Check("learner", "cemrrl/actor/rollout_actor.h", owners));
  EXPECT_TRUE(Check("actor", "cemrrl/learner/sac.h", owners));
  EXPECT_TRUE(Check("learner", "cemrrl/idl/endpoints.h", owners));  // the transport
  EXPECT_TRUE(Check("sim", "cemrrl/nn/mlp.h", owners));
  EXPECT_TRUE(Check("policy", "cemrrl/sim/env.h", owners));
  EXPECT_TRUE(Check("run", "cemrrl/nonexistent/header.h", owners));
  // And what it allows.
  EXPECT_FALSE(Check("learner", "cemrrl/idl/config.h", owners));
  EXPECT_FALSE(Check("learner", "cemrrl/proto/config.pb.h", owners));
  EXPECT_FALSE(Check("run", "cemrrl/run/version.h", owners));
  EXPECT_FALSE(Check("cli", "cemrrl/run/launcher.h", owners));
}

}  // namespace
