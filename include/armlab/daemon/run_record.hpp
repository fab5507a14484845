#pragma once
// The result record of a task run: one JSON object a line, appended to <state>/results.jsonl, so
// every run, finished, failed or stopped, leaves what it did behind: the task, scene and seed, each
// step with its start and end on the cell's clock, every retry and why, the world model at the
// end, the score and the outcome.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "armlab/cell/sim_run.hpp"
#include "armlab/core/result.hpp"

namespace armlab::daemon {

struct RunRecordInfo {
  std::string task;  // what was run ("pick_n_stack")
  std::string scene;
  std::uint64_t seed = 0;
  std::string mode;        // "lockstep" or "realtime"
  std::string started_at;  // UTC, ISO 8601
};

// The current UTC time as ISO 8601 ("2026-12-17T16:20:05Z").
std::string utc_now_iso8601();

// The world model's blocks as the record and the socket show them; WorldBlock::colour indexes
// `colour_names`.
nlohmann::json world_json(const std::vector<vision::WorldBlock>& blocks,
                          const std::vector<std::string>& colour_names);

// The record of a run that returned.
nlohmann::json run_record(const RunRecordInfo& info, const cell::SimRunResult& result);
// The record of a run that ended in an error before it could return a result.
nlohmann::json failed_run_record(const RunRecordInfo& info, const std::string& error);

// Appends `record` as one line to `file` (made with its folder when missing), flushed to disk.
Status append_record(const std::filesystem::path& file, const nlohmann::json& record);

}  // namespace armlab::daemon
