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

bool is_png(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  return std::string(magic + 1, 3) == "PNG";
}

// A 2D run gets a density map (sph map, the run's kernel) and the
// conservation plot; --movie a frame per snapshot, and movie.mp4 when
// ffmpeg is installed.
TEST(Plot, Draws2DMapConservationAndMovieFrames) {
  if (!python_with_h5py()) GTEST_SKIP() << "no Python with h5py, numpy and matplotlib";
  TempFolder out("plot_sedov_2d");
  run_in(
      named_scene("sedov", {"problem.dimension=2", "problem.resolution=16", "output.every=0.025"}),
      out.path());
  const std::string command = std::string(SPH_PYTHON_TOOLS) + "/plot " + out.path().string() +
                              " --sph " + SPH_BINARY + " --pixels 48 --movie > /dev/null 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  for (const char* name :
       {"snapshot_0002.png", "snapshot_0002_map.png", "conservation.png", "frames/frame_0000.png",
        "frames/frame_0001.png", "frames/frame_0002.png"})
    EXPECT_TRUE(is_png(out.path() / name)) << name;
  EXPECT_FALSE(std::filesystem::exists(out.path() / "frames/frame_0003.png"));
  if (std::system("command -v ffmpeg >/dev/null 2>&1") == 0)
    EXPECT_GT(std::filesystem::file_size(out.path() / "movie.mp4"), 1000u);
  else
    EXPECT_FALSE(std::filesystem::exists(out.path() / "movie.mp4"));
}

}  // namespace
