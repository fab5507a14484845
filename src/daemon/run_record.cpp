#include "armlab/daemon/run_record.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace armlab::daemon {
namespace {

nlohmann::json header(const RunRecordInfo& info) {
  return {{"task", info.task},
          {"scene", info.scene},
          {"seed", info.seed},
          {"mode", info.mode},
          {"started_at", info.started_at}};
}

}  // namespace

std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

nlohmann::json world_json(const std::vector<vision::WorldBlock>& blocks,
                          const std::vector<std::string>& colour_names) {
  nlohmann::json world = nlohmann::json::array();
  for (const vision::WorldBlock& b : blocks) {
    const bool named = b.colour >= 0 && static_cast<std::size_t>(b.colour) < colour_names.size();
    world.push_back(
        {{"id", b.id},
         {"colour",
          named ? colour_names[static_cast<std::size_t>(b.colour)] : std::string("unknown")},
         {"side_m", b.side_m},
         {"top_centre_m",
          {b.top_centre_world_m.x(), b.top_centre_world_m.y(), b.top_centre_world_m.z()}},
         {"yaw_rad", b.yaw_rad},
         {"level", b.level},
         {"sightings", b.sightings},
         {"hidden", b.hidden}});
  }
  return world;
}

nlohmann::json run_record(const RunRecordInfo& info, const cell::SimRunResult& result) {
  nlohmann::json out = header(info);
  // A step lasts until the next begins; the last, until the run ended.
  nlohmann::json steps = nlohmann::json::array();
  for (std::size_t i = 0; i < result.steps.size(); ++i) {
    const double end_s = i + 1 < result.steps.size() ? result.steps[i + 1].at_s : result.sim_time_s;
    steps.push_back(
        {{"what", result.steps[i].what}, {"start_s", result.steps[i].at_s}, {"end_s", end_s}});
  }
  out["steps"] = std::move(steps);
  out["retries"] = result.task_run ? result.task_run->retries : result.stacking.retries;
  if (result.task_run) out["skipped"] = result.task_run->skipped;
  out["world"] = world_json(result.world, result.colour_names);
  out["score"] = sim::to_json(result.score);
  out["sim_time_s"] = result.sim_time_s;
  out["wall_time_s"] = result.wall_time_s;
  // A stop asked says "interrupted", first or after the step it broke into ("file:l:c: stack: ").
  const bool interrupted = result.task_status.rfind("interrupted", 0) == 0 ||
                           result.task_status.find(": interrupted") != std::string::npos;
  out["outcome"] = result.task_ok ? "done" : interrupted ? "stopped" : "failed";
  out["status"] = result.task_ok ? std::string("task done") : result.task_status;
  return out;
}

nlohmann::json failed_run_record(const RunRecordInfo& info, const std::string& error) {
  nlohmann::json out = header(info);
  out["outcome"] = "error";
  out["status"] = error;
  return out;
}

Status append_record(const std::filesystem::path& file, const nlohmann::json& record) {
  std::error_code ec;
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path(), ec);
  if (ec) return make_error("cannot make " + file.parent_path().string() + ": " + ec.message());
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) return make_error("cannot open " + file.string() + ": " + std::strerror(errno));
  // One write of the whole line, so records appended by two runs never interleave.
  const std::string line = record.dump() + "\n";
  const ssize_t written = ::write(fd, line.data(), line.size());
  const int write_errno = errno;
  const bool synced = ::fsync(fd) == 0;
  ::close(fd);
  if (written != static_cast<ssize_t>(line.size()))
    return make_error("cannot write " + file.string() + ": " + std::strerror(write_errno));
  if (!synced) return make_error("cannot flush " + file.string() + " to disk");
  return Status::success();
}

}  // namespace armlab::daemon
