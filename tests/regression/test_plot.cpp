// tools/plot draws a finished run against the exact solution (a PNG).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "../support/scene_runner.hpp"

namespace {

using namespace sph::testing_support;

bool python_with_h5py() {
  return std::system("/usr/bin/python3 -c 'import h5py, numpy, matplotlib' >/dev/null 2>&1") == 0 ||
         std::system("python3 -c 'import h5py, numpy, matplotlib' >/dev/null 2>&1") == 0;
}

TEST(Plot, DrawsTheSodRunAgainstTheExactSolution) {
  if (!python_with_h5py()) GTEST_SKIP() << "no Python with h5py, numpy and matplotlib";
  TempFolder out("plot_sod");
  run_in(named_scene("sod", {"problem.resolution=80", "output.every=0"}), out.path());
  const auto png = out.path() / "sod.png";
  const std::string command = std::string(SPH_PYTHON_TOOLS) + "/plot " + out.path().string() +
                              " --sph " + SPH_BINARY + " --out " + png.string() + " > /dev/null";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  std::ifstream in(png, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  EXPECT_GT(std::filesystem::file_size(png), 10000u);
}

}  // namespace
