#include "armlab/core/config.hpp"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

namespace armlab::config {

struct Value::Context {
  std::string file;
  Diagnostics* diagnostics = nullptr;
};

void Diagnostics::throw_if_any() const {
  if (!items_.empty()) throw ConfigError(items_);
}

// ---------------------------------------------------------------------------------------------
// Value

Value::Value(const YAML::Node& node, std::string path, std::shared_ptr<Context> context,
             bool missing)
    : node_(node), path_(std::move(path)), context_(std::move(context)), missing_(missing) {}

int Value::line() const {
  if (missing_ || !node_.IsDefined()) return 0;
  const auto mark = node_.Mark();
  return mark.line >= 0 ? mark.line + 1 : 0;
}

int Value::column() const {
  if (missing_ || !node_.IsDefined()) return 0;
  const auto mark = node_.Mark();
  return mark.column >= 0 ? mark.column + 1 : 0;
}

void Value::error(const std::string& message) const {
  context_->diagnostics->add(ConfigDiagnostic{context_->file, line(), column(), path_, message});
}

void Value::type_error(std::string_view expected) const {
  if (missing_) return;
  std::string got = "nothing";
  if (node_.IsScalar()) got = "'" + node_.Scalar() + "'";
  if (node_.IsSequence()) got = "a list";
  if (node_.IsMap()) got = "a mapping";
  error("expected " + std::string(expected) + ", got " + got);
}

namespace {
std::string quantity_hint(Quantity quantity) {
  const auto unit = si_unit(quantity);
  if (unit.empty()) return "a number";
  return "a number in " + std::string(unit) + " or a string with a unit";
}
}  // namespace

double Value::number(Quantity quantity) const {
  if (missing_) return 0.0;
  if (!node_.IsScalar()) {
    type_error(quantity_hint(quantity));
    return 0.0;
  }
  auto parsed = parse_quantity(node_.Scalar(), quantity);
  if (!parsed) {
    error(parsed.error().message);
    return 0.0;
  }
  return *parsed;
}

double Value::number_in(Quantity quantity, double min, double max) const {
  const std::size_t reported = context_->diagnostics->size();
  const double v = number(quantity);
  // Not a number (reported) or missing: no range to judge, so one mistake is reported once.
  if (missing_ || context_->diagnostics->size() != reported) return v;
  if (v < min || v > max) {
    std::ostringstream msg;
    msg << v << " " << si_unit(quantity) << " is out of range [" << min << ", " << max << "]";
    error(msg.str());
  }
  return v;
}

std::int64_t Value::integer() const {
  if (missing_) return 0;
  if (!node_.IsScalar()) {
    type_error("an integer");
    return 0;
  }
  const std::string& s = node_.Scalar();
  std::int64_t v = 0;
  std::size_t used = 0;
  try {
    v = std::stoll(s, &used, 0);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != s.size()) {
    type_error("an integer");
    return 0;
  }
  return v;
}

std::int64_t Value::integer_in(std::int64_t min, std::int64_t max) const {
  const std::size_t reported = context_->diagnostics->size();
  const std::int64_t v = integer();
  if (!missing_ && context_->diagnostics->size() == reported && (v < min || v > max)) {
    error(std::to_string(v) + " is out of range [" + std::to_string(min) + ", " +
          std::to_string(max) + "]");
  }
  return v;
}

bool Value::boolean() const {
  if (missing_) return false;
  bool b = false;
  if (!node_.IsScalar() || !YAML::convert<bool>::decode(node_, b)) {
    type_error("true or false");
    return false;
  }
  return b;
}

std::string Value::string() const {
  if (missing_) return {};
  if (!node_.IsScalar()) {
    type_error("a string");
    return {};
  }
  return node_.Scalar();
}

std::string Value::choice(const std::vector<std::string>& allowed) const {
  std::string s = string();
  if (missing_ || !node_.IsScalar()) return s;
  if (std::find(allowed.begin(), allowed.end(), s) != allowed.end()) return s;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  std::string msg = "'" + s + "' is not one of: " + list;
  const std::string near = nearest(s, allowed);
  if (!near.empty()) msg += " (did you mean '" + near + "'?)";
  error(msg);
  return s;
}

std::vector<double> Value::numbers(Quantity quantity, std::size_t count) const {
  std::vector<double> out;
  if (missing_) return std::vector<double>(count, 0.0);
  if (!node_.IsSequence()) {
    type_error(count ? "a list of " + std::to_string(count) + " numbers"
                     : std::string("a list of numbers"));
    return std::vector<double>(count, 0.0);
  }
  if (count != 0 && node_.size() != count) {
    error("expected " + std::to_string(count) + " numbers, got " + std::to_string(node_.size()));
    return std::vector<double>(count, 0.0);
  }
  for (const auto& item : list()) out.push_back(item.number(quantity));
  return out;
}

Vec3 Value::vec3(Quantity quantity) const {
  const auto v = numbers(quantity, 3);
  return Vec3(v[0], v[1], v[2]);
}

Map Value::map() const {
  if (!missing_ && !node_.IsMap()) {
    type_error("a mapping (key: value lines)");
    return Map(Value(YAML::Node(), path_, context_, true));
  }
  return Map(*this);
}

std::vector<Value> Value::list() const {
  std::vector<Value> out;
  if (missing_) return out;
  if (!node_.IsSequence()) {
    type_error("a list");
    return out;
  }
  for (std::size_t i = 0; i < node_.size(); ++i) {
    out.push_back(Value(node_[i], path_ + "[" + std::to_string(i) + "]", context_, false));
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Map

namespace {
std::string child_path(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}
}  // namespace

bool Map::has(std::string_view key) const {
  if (self_.missing_) return false;
  return static_cast<bool>(self_.node_[std::string(key)]);
}

std::optional<Value> Map::optional(std::string_view key) {
  known_.emplace_back(key);
  if (!has(key)) return std::nullopt;
  return Value(self_.node_[std::string(key)], child_path(self_.path_, key), self_.context_, false);
}

Value Map::required(std::string_view key) {
  if (auto v = optional(key)) return *v;
  if (!self_.missing_) {
    ConfigDiagnostic d{self_.context_->file, self_.line(), self_.column(), self_.path_,
                       "missing required key '" + std::string(key) + "'"};
    self_.context_->diagnostics->add(std::move(d));
  }
  return Value(YAML::Node(), child_path(self_.path_, key), self_.context_, true);
}

double Map::number_or(std::string_view key, Quantity quantity, double fallback) {
  auto v = optional(key);
  return v ? v->number(quantity) : fallback;
}

bool Map::boolean_or(std::string_view key, bool fallback) {
  auto v = optional(key);
  return v ? v->boolean() : fallback;
}

std::string Map::string_or(std::string_view key, std::string fallback) {
  auto v = optional(key);
  return v ? v->string() : std::move(fallback);
}

void Map::finish() const {
  if (self_.missing_ || !self_.node_.IsMap()) return;
  for (const auto& entry : self_.node_) {
    const std::string key = entry.first.Scalar();
    if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
    std::string msg = "unknown key '" + key + "'";
    const std::string near = nearest(key, known_);
    if (!near.empty()) msg += " (did you mean '" + near + "'?)";
    const auto mark = entry.first.Mark();
    self_.context_->diagnostics->add(ConfigDiagnostic{
        self_.context_->file, mark.line + 1, mark.column + 1, child_path(self_.path_, key), msg});
  }
}

// ---------------------------------------------------------------------------------------------
// Document

Document::Document(const YAML::Node& node, std::shared_ptr<Value::Context> context, bool parsed)
    : node_(node), context_(std::move(context)), parsed_(parsed) {}

const std::string& Document::name() const {
  return context_->file;
}

namespace {

// Walks the parse events of a document and reports every mapping key written twice. yaml-cpp keeps
// both and a lookup takes one of them, so a repeated key would silently win or lose; the events
// still carry both marks, and walking events (not nodes) cannot loop on aliases.
const std::string kNullKey = "~";

class DuplicateKeyFinder final : public YAML::EventHandler {
 public:
  DuplicateKeyFinder(const std::string& file, Diagnostics& diagnostics)
      : file_(file), diagnostics_(diagnostics) {}

  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { leaf(mark, &kNullKey); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { leaf(mark, nullptr); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                const std::string& value) override {
    leaf(mark, &value);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    open(mark, false);
  }
  void OnSequenceEnd() override { stack_.pop_back(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {
    open(mark, true);
  }
  void OnMapEnd() override { stack_.pop_back(); }

 private:
  struct Container {
    bool is_map = false;
    std::string path;
    bool expect_key = true;   // maps: the next node is a key
    std::size_t index = 0;    // lists: the next item's index
    std::string pending_key;  // maps: the key whose value comes next
    std::map<std::string, YAML::Mark> keys;
  };

  // The key path of the node about to start in the innermost container, and moves past it.
  std::string next_child_path() {
    if (stack_.empty()) return {};
    Container& c = stack_.back();
    if (!c.is_map) return c.path + "[" + std::to_string(c.index++) + "]";
    if (c.expect_key) {  // a complex (non-scalar) key: nothing to compare, no path of its own
      c.expect_key = false;
      c.pending_key.clear();
      return c.path;
    }
    c.expect_key = true;
    return c.path.empty() ? c.pending_key : c.path + "." + c.pending_key;
  }

  // A node without children; `key` is its text when it can be compared as a key (not an alias).
  void leaf(const YAML::Mark& mark, const std::string* key) {
    if (stack_.empty() || !stack_.back().is_map || !stack_.back().expect_key || key == nullptr) {
      (void)next_child_path();
      return;
    }
    Container& c = stack_.back();
    c.expect_key = false;
    c.pending_key = *key;
    const auto [first, inserted] = c.keys.emplace(c.pending_key, mark);
    if (inserted) return;
    const std::string path = c.path.empty() ? c.pending_key : c.path + "." + c.pending_key;
    diagnostics_.add(
        ConfigDiagnostic{file_, mark.line + 1, mark.column + 1, path,
                         "duplicate key '" + c.pending_key + "' (first at line " +
                             std::to_string(first->second.line + 1) + ", column " +
                             std::to_string(first->second.column + 1) +
                             "): a key may appear once in a mapping; remove one of them"});
  }

  void open(const YAML::Mark&, bool is_map) {
    Container c;
    c.is_map = is_map;
    c.path = next_child_path();
    stack_.push_back(std::move(c));
  }

  const std::string& file_;
  Diagnostics& diagnostics_;
  std::vector<Container> stack_;
};

void report_duplicate_keys(const std::string& text, const std::string& file,
                           Diagnostics& diagnostics) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  DuplicateKeyFinder finder(file, diagnostics);
  parser.HandleNextDocument(finder);
}

}  // namespace

Document Document::parse(const std::string& text, std::string name, Diagnostics& diagnostics) {
  auto context = std::make_shared<Value::Context>(Value::Context{std::move(name), &diagnostics});
  try {
    YAML::Node node = YAML::Load(text);
    report_duplicate_keys(text, context->file, diagnostics);
    return Document(node, context, true);
  } catch (const YAML::Exception& e) {
    diagnostics.add(ConfigDiagnostic{context->file, e.mark.line >= 0 ? e.mark.line + 1 : 0,
                                     e.mark.column >= 0 ? e.mark.column + 1 : 0, "",
                                     "YAML syntax error: " + e.msg});
    return Document(YAML::Node(), context, false);
  }
}

Document Document::load_file(const std::filesystem::path& path, Diagnostics& diagnostics) {
  std::ifstream in(path);
  if (!in) {
    auto context = std::make_shared<Value::Context>(Value::Context{path.string(), &diagnostics});
    diagnostics.add(ConfigDiagnostic{path.string(), 0, 0, "",
                                     "cannot open the file (check the path and its permissions)"});
    return Document(YAML::Node(), context, false);
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse(text.str(), path.string(), diagnostics);
}

Map Document::root() const {
  const bool missing = !parsed_;
  Value v(node_, "", context_, missing);
  if (parsed_ && !node_.IsMap()) {
    context_->diagnostics->add(ConfigDiagnostic{
        context_->file, 1, 1, "", "the document must be a mapping of key: value lines"});
    return Map(Value(YAML::Node(), "", context_, true));
  }
  return Map(v);
}

// ---------------------------------------------------------------------------------------------

Transform read_transform(const Value& value) {
  Map m = value.map();
  Vec3 t = Vec3::Zero();
  Vec3 rpy = Vec3::Zero();
  if (auto v = m.optional("translation")) t = v->vec3(Quantity::kLength);
  if (auto v = m.optional("rpy")) rpy = v->vec3(Quantity::kAngle);
  m.finish();
  return make_transform(rotation_rpy(rpy.x(), rpy.y(), rpy.z()), t);
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string nearest(std::string_view word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  const std::size_t allowed = std::max<std::size_t>(2, word.size() / 3);
  return best_distance <= allowed ? best : std::string();
}

}  // namespace armlab::config
