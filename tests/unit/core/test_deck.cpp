// Deck strictness: unknown keys, wrong types, missing keys, ranges, overrides, line numbers.
#include <gtest/gtest.h>

#include "lbdem/core/error.hpp"
#include "lbdem/scene/deck.hpp"

using lbdem::DeckError;
using lbdem::scene::Deck;
using lbdem::scene::Schema;

namespace {

Schema test_schema() {
  Schema s;
  s.table("simulation", "sim", false);
  s.integer("simulation.dimension", "-", "dim").required().range(2, 3);
  s.table("fluid", "fluid");
  s.real("fluid.tau", "-", "relaxation").fallback(0.8).above(0.5);
  s.string("fluid.collision", "op").fallback(std::string("trt")).choices({"bgk", "trt"});
  s.reals("fluid.body_force", "N/m^3", "force").fallback(std::vector<double>{0, 0}).length(2, 3);
  s.table("fluid.inlet", "inlet");
  s.real("fluid.inlet.velocity", "m/s", "mean velocity").required().at_least(0);
  s.table("particles", "dem");
  s.real("particles.diameter", "m", "d").required().above(0);
  s.string("fluid.every", "auto or a count").fallback(std::string("auto")).or_integer();
  return s;
}

std::string error_of(const std::string& toml, std::vector<std::string> sets = {}) {
  static const Schema schema = test_schema();
  try {
    Deck::from_string(toml, schema, sets, "deck.toml");
  } catch (const DeckError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Deck, DefaultsAndPresence) {
  const Schema schema = test_schema();
  const Deck d = Deck::from_string("[simulation]\ndimension = 2\n[fluid]\n", schema);
  EXPECT_TRUE(d.has("fluid"));
  EXPECT_FALSE(d.has("particles"));
  EXPECT_DOUBLE_EQ(d.real("fluid.tau"), 0.8);
  EXPECT_EQ(d.string("fluid.collision"), "trt");
  EXPECT_FALSE(d.given("fluid.tau"));
  EXPECT_EQ(d.where("fluid.tau"), "default");
  EXPECT_FALSE(d.has_value("particles.diameter"));  // table absent: no required check
}

TEST(Deck, UnknownKeyNamesKeyLineAndSuggestion) {
  const std::string e = error_of("[simulation]\ndimension = 2\n[fluid]\nta = 0.7\n");
  EXPECT_NE(e.find("fluid.ta"), std::string::npos) << e;
  EXPECT_NE(e.find("deck.toml:4"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean fluid.tau"), std::string::npos) << e;
}

TEST(Deck, UnknownTable) {
  const std::string e = error_of("[simulation]\ndimension = 2\n[fluidd]\n");
  EXPECT_NE(e.find("unknown table"), std::string::npos) << e;
  EXPECT_NE(e.find("[fluid]"), std::string::npos) << e;
}

TEST(Deck, WrongType) {
  const std::string e = error_of("[simulation]\ndimension = 2\n[fluid]\ntau = \"fast\"\n");
  EXPECT_NE(e.find("fluid.tau"), std::string::npos) << e;
  EXPECT_NE(e.find("expected number"), std::string::npos) << e;
  EXPECT_NE(error_of("[simulation]\ndimension = 2.5\n").find("expected integer"),
            std::string::npos);
}

// A string key that also takes an integer ("auto" or a count, as coupling.interval): the deck's
// integer and a --set integer read as its decimal text; anything else is still a type error.
TEST(Deck, StringOrIntegerKey) {
  const Schema schema = test_schema();
  const std::string base = "[simulation]\ndimension = 2\n[fluid]\n";
  EXPECT_EQ(Deck::from_string(base, schema).string("fluid.every"), "auto");
  EXPECT_EQ(Deck::from_string(base + "every = 4\n", schema).string("fluid.every"), "4");
  EXPECT_EQ(Deck::from_string(base + "every = \"7\"\n", schema).string("fluid.every"), "7");
  EXPECT_EQ(Deck::from_string(base, schema, {"fluid.every=12"}).string("fluid.every"), "12");
  const std::string e = error_of(base + "every = 2.5\n");
  EXPECT_NE(e.find("fluid.every"), std::string::npos) << e;
  EXPECT_NE(e.find("a string or an integer"), std::string::npos) << e;
}

TEST(Deck, MissingRequired) {
  const std::string e = error_of("[fluid]\n");
  EXPECT_NE(e.find("simulation.dimension"), std::string::npos) << e;
  EXPECT_NE(e.find("missing required"), std::string::npos) << e;
  const std::string e2 = error_of("[simulation]\ndimension = 2\n[fluid.inlet]\n");
  EXPECT_NE(e2.find("fluid.inlet.velocity"), std::string::npos) << e2;
}

TEST(Deck, OutOfRangeNamesValueAndLimit) {
  const std::string e = error_of("[simulation]\ndimension = 2\n[fluid]\ntau = 0.5\n");
  EXPECT_NE(e.find("fluid.tau"), std::string::npos) << e;
  EXPECT_NE(e.find("0.5"), std::string::npos) << e;
  EXPECT_NE(e.find("> 0.5"), std::string::npos) << e;
  EXPECT_NE(e.find("deck.toml:4"), std::string::npos) << e;
}

TEST(Deck, ChoicesAndLengths) {
  EXPECT_NE(error_of("[simulation]\ndimension = 2\n[fluid]\ncollision = \"mrt\"\n")
                .find("not one of: bgk, trt"),
            std::string::npos);
  EXPECT_NE(
      error_of("[simulation]\ndimension = 2\n[fluid]\nbody_force = [1.0]\n").find("1 elements"),
      std::string::npos);
}

TEST(Deck, SetOverridesAndIsReportedAsSet) {
  const Schema schema = test_schema();
  const Deck d =
      Deck::from_string("[simulation]\ndimension = 2\n[fluid]\ntau = 0.7\n", schema,
                        {"fluid.tau=0.9", "fluid.collision=bgk", "simulation.dimension=3"});
  EXPECT_DOUBLE_EQ(d.real("fluid.tau"), 0.9);
  EXPECT_EQ(d.string("fluid.collision"), "bgk");  // bare word taken as a string
  EXPECT_EQ(d.integer("simulation.dimension"), 3);
  EXPECT_EQ(d.where("fluid.tau"), "--set");
  // --set can switch a module on by creating its table.
  const Deck d2 =
      Deck::from_string("[simulation]\ndimension = 2\n", schema, {"particles.diameter=1e-5"});
  EXPECT_TRUE(d2.has("particles"));
  EXPECT_NE(error_of("[simulation]\ndimension = 2\n", {"fluid.tau=0.2"}).find("--set"),
            std::string::npos);
  EXPECT_NE(error_of("[simulation]\ndimension = 2\n", {"fluid.nope=1"}).find("unknown key"),
            std::string::npos);
}

TEST(Deck, FailNamesKeyAndLine) {
  const Schema schema = test_schema();
  const Deck d = Deck::from_string("[simulation]\ndimension = 2\n\n[fluid]\n\ntau = 0.7\n", schema,
                                   {}, "x.toml");
  try {
    d.fail("fluid.tau", "conflicts with something");
    FAIL();
  } catch (const DeckError& e) {
    EXPECT_EQ(e.key(), "fluid.tau");
    EXPECT_EQ(e.where(), "x.toml:6");
  }
}

TEST(Deck, SyntaxError) {
  const std::string e = error_of("[simulation]\ndimension = = 2\n");
  EXPECT_NE(e.find("TOML syntax error"), std::string::npos) << e;
  EXPECT_NE(e.find("deck.toml:2"), std::string::npos) << e;
}

TEST(Deck, ResolvedDeckRoundTrips) {
  const Schema schema = test_schema();
  const Deck d = Deck::from_string("[simulation]\ndimension = 2\n[fluid]\ntau = 0.7\n", schema);
  const Deck again = Deck::from_string(d.to_toml(), schema);
  EXPECT_DOUBLE_EQ(again.real("fluid.tau"), 0.7);
  EXPECT_EQ(again.reals("fluid.body_force").size(), 2u);
  EXPECT_NE(d.to_json().find("\"fluid.tau\": 0.7"), std::string::npos) << d.to_json();
}

TEST(Deck, MarkdownListsEveryKey) {
  const Schema schema = test_schema();
  const std::string md = schema.markdown();
  for (const auto& k : schema.keys()) {
    const std::string leaf = k.key.substr(k.key.rfind('.') + 1);
    EXPECT_NE(md.find("`" + leaf + "`"), std::string::npos) << leaf;
  }
}

TEST(Deck, DisabledModuleTableSaysHowToBuildIt) {
  Schema s = test_schema();
  s.disabled_table("porosity", "built without the fluid module");
  try {
    Deck::from_string("[simulation]\ndimension = 2\n[porosity]\nfraction = 0.5\n", s, {}, "d.toml");
    FAIL();
  } catch (const DeckError& e) {
    EXPECT_EQ(e.key(), "porosity");
    EXPECT_NE(std::string(e.what()).find("built without the fluid module"), std::string::npos);
    EXPECT_EQ(e.where(), "d.toml:3");
  }
}
