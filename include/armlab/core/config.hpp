#pragma once
// The validation layer every config and task file goes through. A reader asks for the keys it
// knows; every problem (a YAML syntax error, a wrong type, a missing key, an unknown key with the
// nearest known one suggested, a key written twice in one mapping, a value out of range) becomes a
// diagnostic "file:line:column: key.path: what is wrong", and reading goes on so one run reports
// them all.
//
//   config::Diagnostics diag;
//   auto doc = config::Document::load_file("config/rx200.yaml", diag);
//   config::Map root = doc.root();
//   double len = root.required("tool_length").number(Quantity::kLength);
//   root.finish();          // reports keys nobody asked for
//   diag.throw_if_any();    // ConfigError with every diagnostic
//
// Not realtime-safe (allocates); used at start-up and when a task file is submitted.

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "armlab/core/errors.hpp"
#include "armlab/core/frames.hpp"
#include "armlab/core/units.hpp"

namespace armlab::config {

class Diagnostics {
 public:
  void add(ConfigDiagnostic diagnostic) { items_.push_back(std::move(diagnostic)); }
  bool empty() const { return items_.empty(); }
  std::size_t size() const { return items_.size(); }
  const std::vector<ConfigDiagnostic>& items() const { return items_; }
  // Throws ConfigError holding every diagnostic, if there is any.
  void throw_if_any() const;

 private:
  std::vector<ConfigDiagnostic> items_;
};

class Map;

// One node of a document, with the key path that led to it ("joints[2].limits.velocity").
// A missing value reads as a default and adds no further diagnostics, so one mistake is reported
// once.
class Value {
 public:
  const std::string& path() const { return path_; }
  bool is_missing() const { return missing_; }
  bool is_null() const { return !missing_ && node_.IsNull(); }
  bool is_map() const { return !missing_ && node_.IsMap(); }
  bool is_list() const { return !missing_ && node_.IsSequence(); }
  bool is_scalar() const { return !missing_ && node_.IsScalar(); }

  double number(Quantity quantity = Quantity::kDimensionless) const;
  // Number within [min, max] (SI); out of range is a diagnostic naming the limit.
  double number_in(Quantity quantity, double min, double max) const;
  std::int64_t integer() const;
  std::int64_t integer_in(std::int64_t min, std::int64_t max) const;
  bool boolean() const;
  std::string string() const;
  // One of the given words; otherwise a diagnostic listing them (and the nearest one).
  std::string choice(const std::vector<std::string>& allowed) const;
  // A list of exactly `count` numbers (count 0 means any length).
  std::vector<double> numbers(Quantity quantity, std::size_t count = 0) const;
  Vec3 vec3(Quantity quantity) const;

  Map map() const;
  std::vector<Value> list() const;

  // Adds a diagnostic located at this value.
  void error(const std::string& message) const;

  int line() const;    // 1-based, 0 if unknown
  int column() const;  // 1-based, 0 if unknown

 private:
  friend class Map;
  friend class Document;
  struct Context;
  Value(const YAML::Node& node, std::string path, std::shared_ptr<Context> context, bool missing);
  void type_error(std::string_view expected) const;

  YAML::Node node_;
  std::string path_;
  std::shared_ptr<Context> context_;
  bool missing_ = false;
};

// A mapping whose known keys are the ones the reader asks for.
class Map {
 public:
  Value required(std::string_view key);
  std::optional<Value> optional(std::string_view key);
  bool has(std::string_view key) const;
  // The value of an optional key, or `fallback` (SI) when it is absent.
  double number_or(std::string_view key, Quantity quantity, double fallback);
  bool boolean_or(std::string_view key, bool fallback);
  std::string string_or(std::string_view key, std::string fallback);

  // Reports every key that was never asked for, with the nearest known key suggested.
  void finish() const;

  const Value& value() const { return self_; }

 private:
  friend class Value;
  friend class Document;
  explicit Map(Value self) : self_(std::move(self)) {}
  Value self_;
  std::vector<std::string> known_;
};

// A parsed file (or string), its name used in every diagnostic.
class Document {
 public:
  static Document load_file(const std::filesystem::path& path, Diagnostics& diagnostics);
  static Document parse(const std::string& text, std::string name, Diagnostics& diagnostics);

  // The top-level mapping (a diagnostic if the document is not one).
  Map root() const;
  bool parsed() const { return parsed_; }
  const std::string& name() const;

 private:
  Document(const YAML::Node& node, std::shared_ptr<Value::Context> context, bool parsed);
  YAML::Node node_;
  std::shared_ptr<Value::Context> context_;
  bool parsed_ = false;
};

// A transform written as {translation: [x, y, z], rpy: [roll, pitch, yaw]} (both optional,
// lengths and angles with units allowed).
Transform read_transform(const Value& value);

// Edit distance, for "did you mean" suggestions.
std::size_t edit_distance(std::string_view a, std::string_view b);
// The candidate nearest to `word` if it is close enough to be a plausible typo, else empty.
std::string nearest(std::string_view word, const std::vector<std::string>& candidates);

}  // namespace armlab::config
