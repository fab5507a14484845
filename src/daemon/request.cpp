#include "armlab/daemon/request.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <vector>

#include "armlab/core/config.hpp"

namespace armlab::daemon {
namespace {

using nlohmann::json;
using Command = Request::Command;

struct CommandSpec {
  const char* name;
  Command command;
  std::array<const char*, 2> fields;  // what it takes besides "command" (nullptr: none)
};

constexpr std::array<CommandSpec, 22> kCommands{{
    {"status", Command::kStatus, {}},
    {"stop", Command::kStop, {}},
    {"estop", Command::kEStop, {}},
    {"reset", Command::kReset, {}},
    {"enable", Command::kEnable, {}},
    {"disable", Command::kDisable, {}},
    {"pose", Command::kPose, {"name", nullptr}},
    {"gripper", Command::kGripper, {"action", nullptr}},
    {"snapshot", Command::kSnapshot, {"dir", nullptr}},
    {"blocks", Command::kBlocks, {}},
    {"task_run", Command::kTaskRun, {"task", nullptr}},
    {"task_status", Command::kTaskStatus, {}},
    {"task_cancel", Command::kTaskCancel, {}},
    {"task_list", Command::kTaskList, {}},
    {"world", Command::kWorld, {}},
    {"stats", Command::kStats, {}},
    {"teach_start", Command::kTeachStart, {}},
    {"teach_record", Command::kTeachRecord, {"gripper", nullptr}},
    {"teach_save", Command::kTeachSave, {"file", "times"}},
    {"teach_stop", Command::kTeachStop, {}},
    {"sim_hand", Command::kSimHand, {"joints", nullptr}},
    {"move_to", Command::kMoveTo, {"point_mm", nullptr}},
}};
constexpr const char* kCommandList =
    "status, stop, estop, reset, enable, disable, pose, gripper, snapshot, blocks, task_run, "
    "task_status, task_cancel, task_list, world, stats, teach_start, teach_record, teach_save, "
    "teach_stop, sim_hand, move_to";
constexpr const char* kExample =
    "a request is one JSON object per line, e.g. {\"command\": \"status\"}";

// The known word closest to `word`, as a hint, or empty when none is close enough to be a typo.
std::string did_you_mean(std::string_view word, const std::vector<std::string>& words) {
  if (word.size() > 64) return {};
  const std::string n = config::nearest(word, words);
  return n.empty() ? std::string() : " (did you mean \"" + n + "\"?)";
}

// "the number 5", "the object {...}": what was sent, short enough for one reply line.
std::string describe(const json& value) {
  std::string text =
      value.dump(-1, ' ', /*ensure_ascii=*/true, json::error_handler_t::replace);  // safe to cut
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return std::string("the ") + value.type_name() + " " + text;
}

// A string as JSON shows it ("x", escapes and all), cut to fit one reply line.
std::string quoted(const std::string& s) {
  std::string text = json(s).dump(-1, ' ', /*ensure_ascii=*/true, json::error_handler_t::replace);
  if (text.size() > 60) text = text.substr(0, 56) + "...\"";
  return text;
}

// Parses one JSON value, noting the first duplicate key and whether it nests too deep.
// (json's destructor is noexcept; clang-tidy sees the allocation it may do while flattening.)
struct Checked {  // NOLINT(bugprone-exception-escape)
  json value;
  std::string duplicate_key;
  bool too_deep = false;
};

Checked parse_checked(std::string_view line) {
  Checked out;
  std::vector<std::vector<std::string>> keys;  // one list per open object
  int depth = 0;
  json::parser_callback_t callback = [&](int, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        keys.emplace_back();
        [[fallthrough]];
      case json::parse_event_t::array_start:
        if (++depth > kMaxDepth) out.too_deep = true;
        break;
      case json::parse_event_t::object_end:
        if (!keys.empty()) keys.pop_back();
        [[fallthrough]];
      case json::parse_event_t::array_end:
        --depth;
        break;
      case json::parse_event_t::key:
        if (!keys.empty() && parsed.is_string()) {
          auto& seen = keys.back();
          const std::string& key = parsed.get_ref<const std::string&>();
          if (std::find(seen.begin(), seen.end(), key) != seen.end()) {
            if (out.duplicate_key.empty()) out.duplicate_key = key;
          } else {
            seen.push_back(key);
          }
        }
        break;
      case json::parse_event_t::value:
        break;
    }
    return true;
  };
  out.value = json::parse(line.begin(), line.end(), callback, /*allow_exceptions=*/false);
  return out;
}

Result<std::string> string_field(const json& request, const char* command, const char* field,
                                 const char* needs) {
  const auto it = request.find(field);
  if (it == request.end()) {
    return Error{std::string(command) + ": field \"" + field + "\" is missing: it needs " + needs};
  }
  if (!it->is_string()) {
    return Error{std::string(command) + ": field \"" + field + "\" needs " + needs + "; got " +
                 describe(*it)};
  }
  return it->get<std::string>();
}

// A string field that must be one of two words: the index of the one sent.
Result<std::size_t> choice_field(const json& request, const char* command, const char* field,
                                 const std::array<std::string, 2>& words, const char* noun) {
  const std::string needs = "a string, \"" + words[0] + "\" or \"" + words[1] + "\"";
  const Result<std::string> value = string_field(request, command, field, needs.c_str());
  if (!value) return value.error();
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (*value == words[i]) return i;
  }
  return Error{std::string(command) + ": field \"" + field + "\" is " + quoted(*value) +
               did_you_mean(*value, {words.begin(), words.end()}) + ": the " + noun + " are " +
               words[0] + " and " + words[1]};
}

}  // namespace

const char* to_string(Command command) {
  for (const CommandSpec& spec : kCommands) {
    if (spec.command == command) return spec.name;
  }
  return "?";
}

const char* to_string(Request::Pose pose) {
  return pose == Request::Pose::kHome ? "home" : "sleep";
}

Result<Request> parse_request(std::string_view line) {
  const Checked checked = parse_checked(line);
  if (checked.value.is_discarded()) return Error{"not JSON: " + std::string(kExample)};
  if (!checked.value.is_object()) return Error{"got " + describe(checked.value) + ": " + kExample};
  if (!checked.duplicate_key.empty()) {
    return Error{"duplicate key " + quoted(checked.duplicate_key) +
                 ": give each field once (a repeated key is refused, not last-wins)"};
  }
  if (checked.too_deep)
    return Error{"nested deeper than " + std::to_string(kMaxDepth) + " levels: " + kExample};
  const json& request = checked.value;

  const std::string needs_command = std::string("a string, one of ") + kCommandList;
  const Result<std::string> name =
      string_field(request, "request", "command", needs_command.c_str());
  if (!name) return name.error();
  const auto spec = std::find_if(kCommands.begin(), kCommands.end(),
                                 [&](const CommandSpec& s) { return *name == s.name; });
  if (spec == kCommands.end()) {
    std::vector<std::string> names;
    names.reserve(kCommands.size());
    for (const CommandSpec& s : kCommands) names.emplace_back(s.name);
    return Error{"unknown command " + quoted(*name) + did_you_mean(*name, names) +
                 ": the commands are " + kCommandList};
  }
  for (const auto& item : request.items()) {
    const std::string& key = item.key();
    const bool takes = std::any_of(spec->fields.begin(), spec->fields.end(),
                                   [&](const char* f) { return f != nullptr && key == f; });
    if (key == "command" || takes) continue;
    std::string allowed = "takes only \"command\"";
    for (const char* f : spec->fields) {
      if (f != nullptr) allowed += std::string(" and \"") + f + "\"";
    }
    return Error{std::string(spec->name) + ": unknown field " + quoted(key) +
                 did_you_mean(key, {"command", "name", "action", "dir", "task", "gripper", "file",
                                    "times", "joints", "point_mm"}) +
                 ": " + spec->name + " " + allowed};
  }

  Request r;
  r.command = spec->command;
  switch (r.command) {
    case Command::kPose: {
      const Result<std::size_t> pose =
          choice_field(request, "pose", "name", {"home", "sleep"}, "poses");
      if (!pose) return pose.error();
      r.pose = *pose == 0 ? Request::Pose::kHome : Request::Pose::kSleep;
      break;
    }
    case Command::kGripper: {
      const Result<std::size_t> action =
          choice_field(request, "gripper", "action", {"open", "close"}, "actions");
      if (!action) return action.error();
      r.gripper = *action == 0 ? Request::Gripper::kOpen : Request::Gripper::kClose;
      break;
    }
    case Command::kSnapshot: {
      const Result<std::string> dir =
          string_field(request, "snapshot", "dir", "a string, the folder to write");
      if (!dir) return dir.error();
      if (dir->empty() || dir->find('\0') != std::string::npos) {
        return Error{
            "snapshot: field \"dir\" needs the folder to write, e.g. {\"command\": \"snapshot\", "
            "\"dir\": \"/tmp/snap\"}"};
      }
      r.snapshot_dir = *dir;
      break;
    }
    case Command::kTaskRun: {
      const Result<std::string> task = string_field(
          request, "task_run", "task", "a string: a task file's path, or a shipped task's name");
      if (!task) return task.error();
      if (task->empty() || task->size() > 4096 || task->find('\0') != std::string::npos) {
        return Error{
            "task_run: field \"task\" needs a task file's path or a shipped task's name, e.g. "
            "{\"command\": \"task_run\", \"task\": \"pick_n_stack\"} (armlabctl task list "
            "names them)"};
      }
      r.task = *task;
      break;
    }
    case Command::kTeachRecord:
      if (request.contains("gripper")) {
        const Result<std::size_t> g =
            choice_field(request, "teach_record", "gripper", {"open", "close"}, "actions");
        if (!g) return g.error();
        r.teach_gripper = *g == 0 ? Request::Gripper::kOpen : Request::Gripper::kClose;
      }
      break;
    case Command::kTeachSave: {
      const Result<std::string> file = string_field(
          request, "teach_save", "file", "a string: a name (saved in the state folder) or a path");
      if (!file) return file.error();
      if (file->empty() || file->size() > 4096 || file->find('\0') != std::string::npos)
        return Error{"teach_save: field \"file\" needs a name or a path, e.g. \"cycle\""};
      r.teach_file = *file;
      if (const auto t = request.find("times"); t != request.end()) {
        if (!t->is_number_integer() || *t < 1 || *t > 1000)
          return Error{"teach_save: field \"times\" needs a whole number from 1 to 1000; got " +
                       describe(*t)};
        r.teach_times = t->get<int>();
      }
      break;
    }
    case Command::kSimHand: {
      const auto j = request.find("joints");
      if (j == request.end())
        return Error{
            "sim_hand: field \"joints\" is missing: it needs 5 angles (rad), or null to "
            "let go"};
      if (j->is_null()) break;
      if (!j->is_array() || j->size() != 5 || !std::all_of(j->begin(), j->end(), [](const json& v) {
            return v.is_number() && std::isfinite(v.get<double>());
          })) {
        return Error{"sim_hand: field \"joints\" needs 5 numbers (rad, waist first) or null; got " +
                     describe(*j)};
      }
      std::array<double, 5> q{};
      for (std::size_t i = 0; i < q.size(); ++i) q[i] = (*j)[i].get<double>();
      r.hand_joints_rad = q;
      break;
    }
    case Command::kMoveTo: {
      const auto p = request.find("point_mm");
      const auto fine = [](const json& v) {
        return v.is_number() && std::isfinite(v.get<double>()) && std::abs(v.get<double>()) <= 2000;
      };
      if (p == request.end() || !p->is_array() || p->size() != 3 ||
          !std::all_of(p->begin(), p->end(), fine)) {
        return Error{
            "move_to: field \"point_mm\" needs the tool's point in the world frame, 3 numbers "
            "in mm (each within 2000), e.g. {\"command\": \"move_to\", \"point_mm\": [0, 250, "
            "100]}; got " +
            (p == request.end() ? std::string("nothing") : describe(*p))};
      }
      r.point_mm = {(*p)[0].get<double>(), (*p)[1].get<double>(), (*p)[2].get<double>()};
      break;
    }
    default:
      break;
  }
  return r;
}

std::string describe_move(const Request& request) {
  std::string out = to_string(request.command);
  if (request.command == Request::Command::kTaskRun) out += " " + request.task;
  return out;
}

// Which requests move the arm (or stop it, or let it go limp): logged with who sent them.
bool moves_the_arm(Request::Command c) {
  using C = Request::Command;
  switch (c) {
    case C::kStop:
    case C::kEStop:
    case C::kReset:
    case C::kEnable:
    case C::kDisable:
    case C::kPose:
    case C::kGripper:
    case C::kTaskRun:
    case C::kTaskCancel:
    case C::kTeachStart:
    case C::kTeachRecord:
    case C::kTeachStop:
    case C::kSimHand:
    case C::kMoveTo:
      return true;
    default:
      return false;
  }
}

}  // namespace armlab::daemon
