// The strict configuration layer on its own: a small hand-written schema, TOML
// text typed in each test, and the messages a user would read.
#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "../support/messages.hpp"
#include "sph/config.hpp"

namespace {

using sph::testing_support::config_error_of;
using sph::testing_support::contains;

using sph::Config;
using sph::ConfigError;

sph::Schema test_schema() {
  return {
      sph::required_string_key("problem.generator", "which problem", {"shock_tube", "sound_wave"}),
      sph::integer_key("problem.dimension", 1, "dimensions", 1, 3),
      sph::positive_key("problem.density", 1.0, "background density"),
      sph::string_key("kernel.name", "cubic_spline", "kernel", {"cubic_spline", "quintic_spline"}),
      sph::positive_key("kernel.eta", 1.2, "h = eta (m/rho)^(1/D)"),
      sph::positive_key("density.tolerance", 1e-6, "h iteration tolerance"),
      sph::real_key("eos.gamma", 5.0 / 3.0, "adiabatic index", 1.0,
                    std::numeric_limits<double>::infinity(), true),
      sph::bool_key("output.compress", false, "compress snapshots"),
      sph::real_list_key("output.times", "[]", "snapshot times"),
      sph::real_list_key("problem.left", "[1.0, 0.0, 1.0]", "left state", 3),
      sph::string_list_key("effects.enabled", "[]", "effects", {"viscosity", "gravity"}),
  };
}

std::string load_error(const std::string& text, const std::string& name = "scene.toml") {
  return config_error_of([&] { Config(sph::parse_toml(text, name), test_schema(), name); });
}

Config load(const std::string& text) {
  return Config(sph::parse_toml(text, "scene.toml"), test_schema(), "scene.toml");
}

TEST(Config, FillsDefaultsAndKeepsGivenValues) {
  const Config c = load("[problem]\ngenerator = \"sound_wave\"\n[kernel]\neta = 1.5\n");
  EXPECT_EQ(c.string("problem.generator"), "sound_wave");
  EXPECT_EQ(c.integer("problem.dimension"), 1);
  EXPECT_DOUBLE_EQ(c.real("kernel.eta"), 1.5);
  EXPECT_DOUBLE_EQ(c.real("density.tolerance"), 1e-6);
  EXPECT_EQ(c.string("kernel.name"), "cubic_spline");
  EXPECT_FALSE(c.boolean("output.compress"));
  EXPECT_TRUE(c.real_list("output.times").empty());
  EXPECT_EQ(c.real_list("problem.left"), (std::vector<double>{1.0, 0.0, 1.0}));
  EXPECT_TRUE(c.given("kernel.eta"));
  EXPECT_FALSE(c.given("density.tolerance"));
}

TEST(Config, IntegerIsAcceptedForARealKey) {
  const Config c = load("[problem]\ngenerator = \"sound_wave\"\ndensity = 2\n");
  EXPECT_DOUBLE_EQ(c.real("problem.density"), 2.0);
}

TEST(Config, UnknownKeyNamesKeyLineAndNearestKey) {
  const std::string message = load_error(
      "# a comment\n[problem]\ngenerator = \"sound_wave\"\n\n[kernel]\nname = \"cubic_spline\"\n"
      "etaa = 1.2\n");
  EXPECT_TRUE(contains(message, "scene.toml:7"));
  EXPECT_TRUE(contains(message, "unknown key 'kernel.etaa'"));
  EXPECT_TRUE(contains(message, "did you mean 'kernel.eta'"));
}

TEST(Config, UnknownTableNamesTableLineAndNearestTable) {
  const std::string message =
      load_error("[problem]\ngenerator = \"sound_wave\"\n[kernal]\nname = \"cubic_spline\"\n");
  EXPECT_TRUE(contains(message, "scene.toml:3"));
  EXPECT_TRUE(contains(message, "unknown table [kernal]"));
  EXPECT_TRUE(contains(message, "did you mean [kernel]"));
}

TEST(Config, UnknownKeyFarFromAnyKnownOneHasNoSuggestion) {
  const std::string message =
      load_error("[problem]\ngenerator = \"sound_wave\"\ncompletely_different = 1\n");
  EXPECT_TRUE(contains(message, "unknown key 'problem.completely_different'"));
  EXPECT_FALSE(contains(message, "did you mean"));
}

TEST(Config, ValueWhereATableBelongsIsAnError) {
  const std::string message = load_error("kernel = 3\n[problem]\ngenerator = \"sound_wave\"\n");
  EXPECT_TRUE(contains(message, "scene.toml:1"));
  EXPECT_TRUE(contains(message, "'kernel'"));
  EXPECT_TRUE(contains(message, "table [kernel]"));
}

TEST(Config, WrongTypeNamesKeyValueAndType) {
  const std::string message =
      load_error("[problem]\ngenerator = \"sound_wave\"\n[kernel]\neta = \"abc\"\n");
  EXPECT_TRUE(contains(message, "scene.toml:4"));
  EXPECT_TRUE(contains(message, "'kernel.eta'"));
  EXPECT_TRUE(contains(message, "\"abc\""));
  EXPECT_TRUE(contains(message, "must be a number"));

  const std::string integer =
      load_error("[problem]\ngenerator = \"sound_wave\"\ndimension = 2.5\n");
  EXPECT_TRUE(contains(integer, "'problem.dimension'"));
  EXPECT_TRUE(contains(integer, "2.5"));
  EXPECT_TRUE(contains(integer, "must be an integer"));

  const std::string boolean =
      load_error("[problem]\ngenerator = \"sound_wave\"\n[output]\ncompress = 1\n");
  EXPECT_TRUE(contains(boolean, "'output.compress'"));
  EXPECT_TRUE(contains(boolean, "true or false"));
}

TEST(Config, OutOfRangeNamesKeyValueAndAllowedRange) {
  const std::string density = load_error("[problem]\ngenerator = \"sound_wave\"\ndensity = -1.0\n");
  EXPECT_TRUE(contains(density, "scene.toml:3"));
  EXPECT_TRUE(contains(density, "'problem.density' is -1"));
  EXPECT_TRUE(contains(density, "greater than 0"));

  const std::string gamma = load_error("[problem]\ngenerator = \"sound_wave\"\n[eos]\ngamma = 1\n");
  EXPECT_TRUE(contains(gamma, "'eos.gamma' is 1"));
  EXPECT_TRUE(contains(gamma, "greater than 1"));

  const std::string eta =
      load_error("[problem]\ngenerator = \"sound_wave\"\n[kernel]\neta = 0.0\n");
  EXPECT_TRUE(contains(eta, "'kernel.eta' is 0"));
  EXPECT_TRUE(contains(eta, "greater than 0"));

  const std::string dimension =
      load_error("[problem]\ngenerator = \"sound_wave\"\ndimension = 4\n");
  EXPECT_TRUE(contains(dimension, "'problem.dimension' is 4"));
  EXPECT_TRUE(contains(dimension, "at least 1 and at most 3"));
}

TEST(Config, UnknownChoiceListsTheChoicesAndSuggests) {
  const std::string message =
      load_error("[problem]\ngenerator = \"sound_wave\"\n[kernel]\nname = \"quintic_splin\"\n");
  EXPECT_TRUE(contains(message, "scene.toml:4"));
  EXPECT_TRUE(contains(message, "'kernel.name' is 'quintic_splin'"));
  EXPECT_TRUE(contains(message, "choose one of: cubic_spline, quintic_spline"));
  EXPECT_TRUE(contains(message, "did you mean 'quintic_spline'"));

  const std::string list = load_error(
      "[problem]\ngenerator = \"sound_wave\"\n[effects]\nenabled = [\"viscosity\", \"magic\"]\n");
  EXPECT_TRUE(contains(list, "'effects.enabled' has entry 'magic'"));
  EXPECT_TRUE(contains(list, "viscosity, gravity"));
}

TEST(Config, ListsAreCheckedEntryByEntryAndForLength) {
  const std::string entry =
      load_error("[problem]\ngenerator = \"sound_wave\"\n[output]\ntimes = [0.1, \"a\"]\n");
  EXPECT_TRUE(contains(entry, "'output.times' has entry \"a\""));
  EXPECT_TRUE(contains(entry, "list of numbers"));

  const std::string length =
      load_error("[problem]\ngenerator = \"sound_wave\"\nleft = [1.0, 0.0]\n");
  EXPECT_TRUE(contains(length, "'problem.left'"));
  EXPECT_TRUE(contains(length, "exactly 3 entries"));
}

TEST(Config, MissingRequiredKeyIsNamedWithItsDescription) {
  const std::string message = load_error("[problem]\ndimension = 2\n");
  EXPECT_TRUE(contains(message, "required key 'problem.generator' is missing"));
  EXPECT_TRUE(contains(message, "which problem"));
}

TEST(Config, SyntaxErrorGivesFileLineAndColumn) {
  const std::string message = config_error_of([] {
    sph::parse_toml("[problem]\ngenerator = \"sound_wave\"\n[kernel]\neta = = 3\n", "bad.toml");
  });
  EXPECT_TRUE(contains(message, "bad.toml:4:7"));
  EXPECT_TRUE(contains(message, "TOML syntax error"));
}

TEST(Config, MissingFileIsNamed) {
  const std::string message =
      config_error_of([] { sph::parse_toml_file("/nonexistent/folder/scene.toml"); });
  EXPECT_TRUE(contains(message, "/nonexistent/folder/scene.toml"));
}

class Override : public ::testing::Test {
 protected:
  toml::table document = sph::parse_toml("[problem]\ngenerator = \"sound_wave\"\n", "scene.toml");
  sph::Schema schema = test_schema();
  Config apply(const std::string& assignment) {
    sph::apply_override(document, assignment, schema);
    return Config(document, schema, "scene.toml");
  }
  std::string error(const std::string& assignment) {
    return config_error_of([&] { sph::apply_override(document, assignment, schema); });
  }
};

TEST_F(Override, NumberIsReadAsToml) {
  const Config c = apply("kernel.eta=1.5");
  EXPECT_DOUBLE_EQ(c.real("kernel.eta"), 1.5);
  EXPECT_TRUE(c.given("kernel.eta"));
}

TEST_F(Override, BareWordIsAStringForAStringKey) {
  EXPECT_EQ(apply("kernel.name=quintic_spline").string("kernel.name"), "quintic_spline");
  EXPECT_EQ(apply("kernel.name=\"cubic_spline\"").string("kernel.name"), "cubic_spline");
}

TEST_F(Override, ListsAndBooleans) {
  const Config c = apply("effects.enabled=[\"gravity\"]");
  EXPECT_EQ(c.string_list("effects.enabled"), std::vector<std::string>{"gravity"});
  EXPECT_TRUE(apply("output.compress=true").boolean("output.compress"));
  EXPECT_EQ(apply("output.times=[0.1, 0.2]").real_list("output.times"),
            (std::vector<double>{0.1, 0.2}));
}

TEST_F(Override, WrongTypeNamesKeyAndValue) {
  const std::string message = error("kernel.eta=abc");
  EXPECT_TRUE(contains(message, "kernel.eta"));
  EXPECT_TRUE(contains(message, "'abc'"));
  EXPECT_TRUE(contains(message, "a number"));
  EXPECT_TRUE(contains(error("problem.dimension=2.5"), "must be an integer"));
}

TEST_F(Override, OutOfRangeAndBadChoiceAreRejected) {
  EXPECT_TRUE(contains(error("kernel.eta=-1"), "'kernel.eta' is -1 but must be greater than 0"));
  const std::string choice = error("kernel.name=quintic");
  EXPECT_TRUE(contains(choice, "'quintic'"));
  EXPECT_TRUE(contains(choice, "cubic_spline, quintic_spline"));
}

TEST_F(Override, UnknownKeySuggestsTheNearest) {
  const std::string message = error("kernl.eta=1.0");
  EXPECT_TRUE(contains(message, "unknown key 'kernl.eta'"));
  EXPECT_TRUE(contains(message, "did you mean 'kernel.eta'"));
}

TEST_F(Override, AssignmentWithoutEqualsIsRejected) {
  EXPECT_TRUE(contains(error("kernel.eta"), "expected table.key=value"));
  EXPECT_TRUE(contains(error("=1"), "expected table.key=value"));
}

TEST(Config, ResolvedTomlUsesShortestNumbersAndReadsBack) {
  const Config c = load("[problem]\ngenerator = \"sound_wave\"\n[eos]\ngamma = 1.4\n");
  const std::string text = c.to_toml();
  EXPECT_TRUE(contains(text, "[density]\ntolerance = 1e-06\n"));
  EXPECT_TRUE(contains(text, "gamma = 1.4\n"));
  EXPECT_TRUE(contains(text, "eta = 1.2\n"));
  EXPECT_TRUE(contains(text, "generator = \"sound_wave\""));
  EXPECT_TRUE(contains(text, "left = [1.0, 0.0, 1.0]"));
  // Tables appear in schema order.
  EXPECT_LT(text.find("[problem]"), text.find("[kernel]"));
  EXPECT_LT(text.find("[kernel]"), text.find("[density]"));

  const Config again = Config(sph::parse_toml(text, "resolved"), test_schema(), "resolved");
  EXPECT_EQ(again.to_toml(), text);
  EXPECT_EQ(again.real("density.tolerance"), 1e-6);
  EXPECT_EQ(again.real("eos.gamma"), 1.4);
}

TEST(Config, ResolvedTomlEscapesStrings) {
  sph::Schema schema = test_schema();
  schema.push_back(sph::string_key("problem.description", "", "one line"));
  toml::table document = sph::parse_toml("[problem]\ngenerator = \"sound_wave\"\n", "s");
  document["problem"].as_table()->insert_or_assign("description", "a \"quoted\" \\ back\tslash");
  const Config c(document, schema, "s");
  const Config again(sph::parse_toml(c.to_toml(), "resolved"), schema, "resolved");
  EXPECT_EQ(again.string("problem.description"), "a \"quoted\" \\ back\tslash");
}

TEST(Config, FlattenedListsEveryKeyInSchemaOrder) {
  const Config c = load("[problem]\ngenerator = \"sound_wave\"\n");
  const auto flat = c.flattened();
  ASSERT_EQ(flat.size(), test_schema().size());
  EXPECT_EQ(flat[0], (std::pair<std::string, std::string>{"problem.generator", "sound_wave"}));
  EXPECT_EQ(flat[5].first, "density.tolerance");
  EXPECT_EQ(flat[5].second, "1e-06");
}

TEST(EditDistance, CountsInsertionsDeletionsAndSubstitutions) {
  EXPECT_EQ(sph::edit_distance("", ""), 0u);
  EXPECT_EQ(sph::edit_distance("eta", "eta"), 0u);
  EXPECT_EQ(sph::edit_distance("etaa", "eta"), 1u);
  EXPECT_EQ(sph::edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(sph::edit_distance("", "abc"), 3u);
}

TEST(Nearest, PrefersTheSameTableAndGivesUpWhenFar) {
  const std::vector<std::string> keys{"kernel.eta", "kernel.name", "eos.gamma"};
  EXPECT_EQ(sph::nearest("kernel.etaa", keys), "kernel.eta");
  EXPECT_EQ(sph::nearest("kernel.nmae", keys), "kernel.name");
  EXPECT_EQ(sph::nearest("eos.gama", keys), "eos.gamma");
  EXPECT_EQ(sph::nearest("output.every", keys), "");
}

}  // namespace
