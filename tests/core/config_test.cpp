#include "armlab/core/config.hpp"

#include <gtest/gtest.h>

namespace armlab::config {
namespace {

// Parses `text` as "test.yaml" and returns the diagnostics a reader function left.
template <class Reader>
std::vector<std::string> diagnose(const std::string& text, Reader read) {
  Diagnostics diag;
  Document doc = Document::parse(text, "test.yaml", diag);
  if (doc.parsed()) {
    Map root = doc.root();
    read(root);
  }
  std::vector<std::string> out;
  for (const auto& d : diag.items()) out.push_back(d.str());
  return out;
}

TEST(Config, ReadsNumbersWithUnitsAndNestedKeys) {
  Diagnostics diag;
  auto doc = Document::parse("block:\n  size: 38 mm\n  mass: 0.039\n", "t.yaml", diag);
  Map root = doc.root();
  Map block = root.required("block").map();
  EXPECT_DOUBLE_EQ(block.required("size").number(Quantity::kLength), 0.038);
  EXPECT_DOUBLE_EQ(block.required("mass").number(Quantity::kMass), 0.039);
  block.finish();
  root.finish();
  EXPECT_TRUE(diag.empty());
}

TEST(Config, UnknownKeyIsReportedWithLineColumnAndNearestKnownKey) {
  auto errors = diagnose("tool_length: 0.1\nvelocty_limit: 2\n", [](Map& root) {
    (void)root.required("tool_length").number(Quantity::kLength);
    (void)root.optional("velocity_limit");
    root.finish();
  });
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(
      errors[0],
      "test.yaml:2:1: velocty_limit: unknown key 'velocty_limit' (did you mean 'velocity_limit'?)");
}

TEST(Config, MissingKeyNamesTheKeyAndTheMappingItBelongsIn) {
  auto errors = diagnose("arm:\n  name: rx200\n", [](Map& root) {
    Map arm = root.required("arm").map();
    (void)arm.required("tool_length").number(Quantity::kLength);
  });
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0], "test.yaml:2:3: arm: missing required key 'tool_length'");
}

TEST(Config, TypeErrorSaysWhatWasExpectedAndWhatWasFound) {
  auto errors = diagnose("joints:\n  - name: waist\n    id: [1, 2]\n", [](Map& root) {
    for (const auto& j : root.required("joints").list()) {
      Map m = j.map();
      (void)m.required("name").string();
      (void)m.required("id").integer();
    }
  });
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0], "test.yaml:3:9: joints[0].id: expected an integer, got a list");
}

TEST(Config, OutOfRangeValueNamesTheLimit) {
  auto errors = diagnose("rate: 5 kHz\n", [](Map& root) {
    (void)root.required("rate").number_in(Quantity::kFrequency, 1.0, 1000.0);
  });
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0], "test.yaml:1:7: rate: 5000 Hz is out of range [1, 1000]");
}

TEST(Config, AValueThatIsNotANumberIsReportedOnceNotAlsoAsOutOfRange) {
  auto errors = diagnose("rate: [200]\ncount: many\nsize: 3 kg\n", [](Map& root) {
    (void)root.required("rate").number_in(Quantity::kFrequency, 10.0, 1000.0);
    (void)root.required("count").integer_in(1, 10);
    (void)root.required("size").number_in(Quantity::kLength, 0.01, 1.0);
  });
  ASSERT_EQ(errors.size(), 3u) << ::testing::PrintToString(errors);
  EXPECT_NE(errors[0].find("rate: expected a number"), std::string::npos) << errors[0];
  EXPECT_NE(errors[1].find("count: expected an integer"), std::string::npos) << errors[1];
  EXPECT_NE(errors[2].find("size: unit 'kg' does not fit here"), std::string::npos) << errors[2];
}

TEST(Config, WrongUnitIsAnErrorAtTheValue) {
  auto errors = diagnose("size: 90 deg\n",
                         [](Map& root) { (void)root.required("size").number(Quantity::kLength); });
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("test.yaml:1:7: size: unit 'deg' does not fit here"), std::string::npos);
}

TEST(Config, SyntaxErrorHasALocation) {
  auto errors = diagnose("a: [1, 2\nb: 3\n", [](Map&) {});
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].rfind("test.yaml:", 0), 0u);
  EXPECT_NE(errors[0].find("YAML syntax error"), std::string::npos);
}

TEST(Config, EveryProblemIsReportedNotOnlyTheFirst) {
  auto errors = diagnose("a: x\nb: 1\nc: 2\n", [](Map& root) {
    (void)root.required("a").number(Quantity::kLength);
    (void)root.required("d").number(Quantity::kLength);
    root.finish();  // b and c unknown
  });
  EXPECT_EQ(errors.size(), 4u);
}

TEST(Config, ChoiceSuggestsTheNearestWord) {
  auto errors = diagnose("profile: trapezod\n", [](Map& root) {
    (void)root.required("profile").choice({"trapezoid", "jerk_limited"});
  });
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("did you mean 'trapezoid'?"), std::string::npos);
}

TEST(Config, ThrowIfAnyCarriesEveryDiagnostic) {
  Diagnostics diag;
  auto doc = Document::parse("x: 1\n", "t.yaml", diag);
  Map root = doc.root();
  (void)root.required("y");
  (void)root.required("z");
  try {
    diag.throw_if_any();
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.diagnostics().size(), 2u);
  }
}

TEST(Config, MissingFileIsADiagnosticNotACrash) {
  Diagnostics diag;
  auto doc = Document::load_file("/nonexistent/armlab.yaml", diag);
  EXPECT_FALSE(doc.parsed());
  ASSERT_EQ(diag.size(), 1u);
  EXPECT_NE(diag.items()[0].str().find("cannot open"), std::string::npos);
}

TEST(Config, ReadsTransformsWithUnits) {
  Diagnostics diag;
  auto doc = Document::parse("T: {translation: [0, 150 mm, 1.0], rpy: [180 deg, 0, 90 deg]}\n",
                             "t.yaml", diag);
  Map root = doc.root();
  Transform T = read_transform(root.required("T"));
  EXPECT_TRUE(diag.empty());
  EXPECT_NEAR(T.translation().y(), 0.15, 1e-12);
  EXPECT_NEAR((T.linear() * Vec3::UnitX()).y(), 1.0, 1e-12);   // yaw 90 deg takes x to y
  EXPECT_NEAR((T.linear() * Vec3::UnitZ()).z(), -1.0, 1e-12);  // roll 180 deg flips z
}

TEST(Config, ADuplicateKeyIsReportedAtTheSecondWithWhereTheFirstWas) {
  auto errors = diagnose("name: rx200\ntool_length: 0.1\nname: other\n", [](Map& root) {
    (void)root.required("name").string();
    (void)root.required("tool_length").number(Quantity::kLength);
    root.finish();
  });
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0],
            "test.yaml:3:1: name: duplicate key 'name' (first at line 1, column 1): a key may "
            "appear once in a "
            "mapping; remove one of them");
}

TEST(Config, DuplicateKeysAreFoundInNestedFlowMapsAndListItems) {
  const std::string text =
      "joints:\n"
      "  - name: waist\n"
      "    servo: {id: 1, model: XL430-W250, id: 2}\n"
      "  - name: shoulder\n"
      "    limits:\n"
      "      min: -1\n"
      "      min: -2\n";
  Diagnostics diag;
  const Document doc = Document::parse(text, "arm.yaml", diag);
  EXPECT_TRUE(doc.parsed());
  std::vector<std::string> errors;
  for (const auto& d : diag.items()) errors.push_back(d.str());
  ASSERT_EQ(errors.size(), 2u) << ::testing::PrintToString(errors);
  EXPECT_EQ(
      errors[0].rfind(
          "arm.yaml:3:39: joints[0].servo.id: duplicate key 'id' (first at line 3, column 13)", 0),
      0u)
      << errors[0];
  EXPECT_EQ(
      errors[1].rfind(
          "arm.yaml:7:7: joints[1].limits.min: duplicate key 'min' (first at line 6, column 7)", 0),
      0u)
      << errors[1];
}

TEST(Config, TheSameKeyInDifferentMappingsIsNotADuplicate) {
  Diagnostics diag;
  (void)Document::parse(
      "a: {x: 1, y: 2}\nb: {x: 3}\nlist: [{x: 1}, {x: 2}]\nanchored: &p {x: 1}\nagain: *p\n",
      "t.yaml", diag);
  for (const auto& d : diag.items()) ADD_FAILURE() << d.str();
}

TEST(EditDistance, CountsInsertionsDeletionsAndSubstitutions) {
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  EXPECT_EQ(nearest("velocty", {"velocity", "acceleration"}), "velocity");
  EXPECT_EQ(nearest("zzzzzz", {"velocity", "acceleration"}), "");
}

}  // namespace
}  // namespace armlab::config
