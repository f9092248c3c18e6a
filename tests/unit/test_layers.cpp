// Layers point down: the physics headers (kernel, neighbours, density,
// hydro, eos, effects, timestep, types, domain, particles) include nothing of
// the scene, the configuration or toml++, directly or through the project
// headers they include. Read from the source tree, so that a new include
// that breaks the rule fails here.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

const fs::path kInclude = fs::path(SPH_SOURCE_DIR) / "include";

// The project headers `header` includes ("sph/x.hpp"), and any other
// include it names (<toml++/toml.h>, ...), each followed transitively.
void collect(const std::string& header, std::set<std::string>& seen) {
  if (!seen.insert(header).second) return;
  std::ifstream in(kInclude / header);
  ASSERT_TRUE(in) << "cannot read " << (kInclude / header);
  static const std::regex include_line(R"(^\s*#\s*include\s*[<"]([^>"]+)[>"])");
  std::smatch m;
  for (std::string line; std::getline(in, line);)
    if (std::regex_search(line, m, include_line)) {
      const std::string target = m[1].str();
      if (target.rfind("sph/", 0) == 0)
        collect(target, seen);
      else
        seen.insert(target);
    }
}

TEST(Layers, PhysicsHeadersIncludeNoSceneConfigOrToml) {
  std::vector<std::string> physics{
      "sph/types.hpp",    "sph/domain.hpp",         "sph/particles.hpp",
      "sph/kernel.hpp",   "sph/neighbours.hpp",     "sph/density.hpp",
      "sph/eos.hpp",      "sph/hydro.hpp",          "sph/effects.hpp",
      "sph/timestep.hpp", "sph/right_hand_side.hpp"};
  for (const auto& entry : fs::directory_iterator(kInclude / "sph" / "effects"))
    physics.push_back("sph/effects/" + entry.path().filename().string());
  for (const auto& header : physics) {
    std::set<std::string> reached;
    collect(header, reached);
    for (const char* forbidden : {"sph/scene.hpp", "sph/config.hpp", "toml++/toml.h",
                                  "sph/registry.hpp", "sph/simulation.hpp"})
      EXPECT_EQ(reached.count(forbidden), 0u) << header << " reaches " << forbidden;
  }
}

}  // namespace
