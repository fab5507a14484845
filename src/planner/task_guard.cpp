#include "planner/task_guard.hpp"

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/exceptions.h>
#include <yaml-cpp/parser.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <sstream>
#include <vector>

#include "armlab/planner/task_file.hpp"

namespace armlab::planner::detail {
namespace {

struct Refusal {
  YAML::Mark mark;
  std::string message;
};

// 1-based line and column of byte `at`.
std::pair<int, int> position_of(const std::string& text, std::size_t at) {
  int line = 1;
  int column = 1;
  for (std::size_t i = 0; i < at; ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return {line, column};
}

// The offset of the first byte that is NUL or not part of well-formed UTF-8, or npos.
std::size_t first_binary_byte(const std::string& text) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned char c = s[i];
    if (c == 0) return i;
    std::size_t extra = 0;
    std::uint32_t min = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      extra = 1;
      min = 0x80;
    } else if ((c & 0xF0) == 0xE0) {
      extra = 2;
      min = 0x800;
    } else if ((c & 0xF8) == 0xF0) {
      extra = 3;
      min = 0x10000;
    } else {
      return i;
    }
    if (i + extra >= n) return i;  // cut short by the end of the text
    std::uint32_t code = c & (0x3F >> extra);
    for (std::size_t k = 1; k <= extra; ++k) {
      if ((s[i + k] & 0xC0) != 0x80) return i;
      code = (code << 6) | (s[i + k] & 0x3F);
    }
    if (code < min || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return i;
    i += extra + 1;
  }
  return std::string::npos;
}

// Counts nodes as if every alias were expanded, and the depth they reach, from parse events only.
class ShapeGuard final : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override { leaf(mark, anchor); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                const std::string&) override {
    leaf(mark, anchor);
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    const auto it = anchors_.find(anchor);
    if (it == anchors_.end()) return;  // yaml-cpp reports an unknown alias itself
    add_nodes(mark, it->second.nodes);
    reach(mark, depth() + it->second.depth);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    open(mark, anchor);
  }
  void OnSequenceEnd() override { close(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    open(mark, anchor);
  }
  void OnMapEnd() override { close(); }

 private:
  struct Open {
    YAML::anchor_t anchor = 0;
    std::size_t nodes_before = 0;
    int deepest = 0;
  };
  struct Anchored {
    std::size_t nodes = 0;
    int depth = 0;  // levels it adds where it is used (0 for a scalar)
  };

  int depth() const { return static_cast<int>(open_.size()); }

  void add_nodes(const YAML::Mark& mark, std::size_t count) {
    nodes_ += count;
    if (nodes_ > kMaxTaskNodes) {
      throw Refusal{mark, "the document expands to more than " + std::to_string(kMaxTaskNodes) +
                              " nodes (aliases counted each time they are used): a task file is "
                              "small; write the steps out or use repeat"};
    }
  }
  void reach(const YAML::Mark& mark, int depth) {
    if (depth > kMaxTaskNesting) {
      throw Refusal{mark, "nesting is deeper than " + std::to_string(kMaxTaskNesting) +
                              " levels: a task file is a mapping of steps, a few levels deep"};
    }
    if (!open_.empty()) open_.back().deepest = std::max(open_.back().deepest, depth);
  }
  void leaf(const YAML::Mark& mark, YAML::anchor_t anchor) {
    add_nodes(mark, 1);
    reach(mark, depth());
    if (anchor) anchors_[anchor] = Anchored{1, 0};
  }
  void open(const YAML::Mark& mark, YAML::anchor_t anchor) {
    add_nodes(mark, 1);
    reach(mark, depth() + 1);
    open_.push_back(Open{anchor, nodes_ - 1, depth() + 1});
  }
  void close() {
    const Open o = open_.back();
    open_.pop_back();
    if (o.anchor) anchors_[o.anchor] = Anchored{nodes_ - o.nodes_before, o.deepest - depth()};
    if (!open_.empty()) open_.back().deepest = std::max(open_.back().deepest, o.deepest);
  }

  std::vector<Open> open_;
  std::map<YAML::anchor_t, Anchored> anchors_;
  std::size_t nodes_ = 0;
};

}  // namespace

bool guard_task_text(const std::string& text, const std::string& file,
                     config::Diagnostics& diagnostics) {
  if (text.size() > kMaxTaskFileBytes) {
    diagnostics.add(ConfigDiagnostic{file, 0, 0, "",
                                     "the file is " + std::to_string(text.size()) +
                                         " bytes; a task file may be at most 1 MiB (" +
                                         std::to_string(kMaxTaskFileBytes) + " bytes)"});
    return false;
  }
  if (const std::size_t at = first_binary_byte(text); at != std::string::npos) {
    const auto [line, column] = position_of(text, at);
    std::ostringstream msg;
    msg << "binary content (byte 0x" << std::hex
        << static_cast<int>(static_cast<unsigned char>(text[at]))
        << (text[at] == '\0' ? ", NUL" : ", not UTF-8") << "): a task file is UTF-8 text";
    diagnostics.add(ConfigDiagnostic{file, line, column, "", msg.str()});
    return false;
  }
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    ShapeGuard guard;
    parser.HandleNextDocument(guard);
  } catch (const Refusal& r) {
    diagnostics.add(ConfigDiagnostic{file, r.mark.line + 1, r.mark.column + 1, "", r.message});
    return false;
  } catch (const YAML::Exception&) {
    // A syntax error: Document::parse reports it with its mark.
  }
  return true;
}

}  // namespace armlab::planner::detail
