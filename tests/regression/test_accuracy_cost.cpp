// tools/accuracy_cost --quick, run as a user would: Sod in 1D at resolutions
// 64, 128 and 256 with the cubic spline at its default eta, leapfrog and one
// ARKODE setting. The errors it tabulates come from `sph compare` against the
// exact Riemann solution, so the check is against that solution, not stored
// numbers: every error is finite and the density error falls as the
// resolution rises.
// Skipped when no Python here can import h5py, numpy and matplotlib (exit 77).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::string quote(const fs::path& path) {
  std::string quoted(1, '\'');
  quoted += path.string();
  quoted += '\'';
  return quoted;
}

// RFC 4180 records: fields may be quoted, with "" for a quote inside.
std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> records;
  std::vector<std::string> record;
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      record.push_back(field);
      field.clear();
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      record.push_back(field);
      field.clear();
      records.push_back(record);
      record.clear();
    } else {
      field += c;
    }
  }
  if (!field.empty() || !record.empty()) {
    record.push_back(field);
    records.push_back(record);
  }
  return records;
}

double to_number(const std::string& text) {
  if (text.empty()) return std::nan("");
  std::size_t used = 0;
  const double value = std::stod(text, &used);
  return used == text.size() ? value : std::nan("");
}

class AccuracyCost : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("sph_test_accuracy_cost_" + std::to_string(::getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    const fs::path out = *dir_ / "out", log = *dir_ / "stdout.txt", err = *dir_ / "stderr.txt";
    // One OpenMP thread unless the caller chose: the test needs the errors, not fast
    // timings, and ctest runs other tests beside it.
    const std::string command = "OMP_NUM_THREADS=${OMP_NUM_THREADS:-1} " +
                                quote(fs::path(SPH_PYTHON_TOOLS) / "accuracy_cost") +
                                " --quick --out " + quote(out) + " --sph " + quote(SPH_BINARY) +
                                " >" + quote(log) + " 2>" + quote(err) + " </dev/null";
    const int raw = std::system(command.c_str());
    status_ = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    output_ = new std::string(read_file(log) + read_file(err));
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(*dir_, ec);
    delete dir_;
    delete output_;
  }
  void SetUp() override {
    if (status_ == 77) GTEST_SKIP() << *output_;
    ASSERT_EQ(status_, 0) << *output_;
  }
  static fs::path out() { return *dir_ / "out"; }

  // The rows of results.csv as column name -> text.
  static std::vector<std::map<std::string, std::string>> rows(std::vector<std::string>* header) {
    const auto records = parse_csv(read_file(out() / "results.csv"));
    std::vector<std::map<std::string, std::string>> result;
    if (records.empty()) return result;
    *header = records.front();
    for (std::size_t r = 1; r < records.size(); ++r) {
      std::map<std::string, std::string> row;
      for (std::size_t c = 0; c < records[r].size() && c < header->size(); ++c)
        row[(*header)[c]] = records[r][c];
      row["(fields)"] = std::to_string(records[r].size());
      result.push_back(row);
    }
    return result;
  }

 private:
  static inline fs::path* dir_ = nullptr;
  static inline int status_ = -1;
  static inline std::string* output_ = nullptr;
};

TEST_F(AccuracyCost, WritesTheTableAndThePlots) {
  for (const char* name : {"results.csv", "results.md", "work_precision.png", "convergence.png"})
    EXPECT_TRUE(fs::is_regular_file(out() / name)) << name;
  for (const char* png : {"work_precision.png", "convergence.png"})
    EXPECT_EQ(read_file(out() / png).substr(0, 8), "\x89PNG\r\n\x1a\n") << png;
  const std::string md = read_file(out() / "results.md");
  for (const char* part : {"OMP_NUM_THREADS", "Pareto front", "Fastest setting per error level",
                           "Best setting per time budget", "Convergence orders"})
    EXPECT_NE(md.find(part), std::string::npos) << part;
  EXPECT_FALSE(fs::exists(out() / "runs"));  // run folders are removed without --keep-runs
}

TEST_F(AccuracyCost, CsvHasTheDocumentedColumnsAndOneRowPerSetting) {
  std::vector<std::string> header;
  const auto table = rows(&header);
  const std::vector<std::string> documented = {
      "scene",      "dimension",   "particles",   "resolution",  "kernel",          "eta",
      "integrator", "method",      "rtol",        "steps",       "rhs_evaluations", "wall_seconds",
      "L1_density", "L1_velocity", "L1_pressure", "energy_error"};
  ASSERT_GE(header.size(), documented.size());
  EXPECT_TRUE(std::equal(documented.begin(), documented.end(), header.begin()));
  for (const char* column : {"status", "message", "repeats"})
    EXPECT_NE(std::find(header.begin(), header.end(), column), header.end()) << column;

  ASSERT_EQ(table.size(), 6u);  // 3 resolutions x (leapfrog, ARKODE BS3 1e-3)
  std::map<std::string, int> per_integrator;
  for (const auto& row : table) {
    EXPECT_EQ(row.at("(fields)"), std::to_string(header.size()));
    EXPECT_EQ(row.at("status"), "ok") << row.at("message");
    EXPECT_EQ(row.at("scene"), "sod");
    EXPECT_EQ(row.at("dimension"), "1");
    EXPECT_EQ(row.at("kernel"), "cubic_spline");
    // cubic_spline:default, resolved by the tool to the kernel's 1D default (sph kernels)
    // and recorded as the eta the run used.
    EXPECT_EQ(to_number(row.at("eta")), 1.05);
    EXPECT_EQ(row.at("repeats"), "1");
    ++per_integrator[row.at("integrator") + " " + row.at("method") + " " + row.at("rtol")];
    for (const char* column : {"L1_density", "L1_velocity", "L1_pressure", "energy_error",
                               "wall_seconds", "particles", "steps", "rhs_evaluations"}) {
      const double value = to_number(row.at(column));
      EXPECT_TRUE(std::isfinite(value) && value >= 0) << column << " = '" << row.at(column) << "'";
    }
    EXPECT_GT(to_number(row.at("L1_density")), 0);
    EXPECT_GE(to_number(row.at("rhs_evaluations")), to_number(row.at("steps")));
  }
  EXPECT_EQ(per_integrator["leapfrog  "], 3);
  EXPECT_EQ(per_integrator["arkode bogacki_shampine_3 0.001"], 3);
}

TEST_F(AccuracyCost, DensityErrorFallsWithResolutionInEverySeries) {
  std::vector<std::string> header;
  // series -> resolution -> (particles, L1_density)
  std::map<std::string, std::map<int, std::pair<double, double>>> series;
  for (const auto& row : rows(&header)) {
    const std::string key = row.at("kernel") + " " + row.at("eta") + " " + row.at("integrator") +
                            " " + row.at("method") + " " + row.at("rtol");
    series[key][std::stoi(row.at("resolution"))] = {to_number(row.at("particles")),
                                                    to_number(row.at("L1_density"))};
  }
  ASSERT_EQ(series.size(), 2u);
  for (const auto& [key, points] : series) {
    ASSERT_EQ(points.size(), 3u) << key;
    std::vector<int> resolutions;
    for (const auto& point : points) resolutions.push_back(point.first);
    EXPECT_EQ(resolutions, (std::vector<int>{64, 128, 256})) << key;
    for (auto it = std::next(points.begin()); it != points.end(); ++it) {
      const auto& [coarse_particles, coarse_error] = std::prev(it)->second;
      const auto& [fine_particles, fine_error] = it->second;
      EXPECT_GT(fine_particles, coarse_particles) << key;
      EXPECT_LT(fine_error, coarse_error) << key << " at resolution " << it->first;
    }
  }
}

}  // namespace
