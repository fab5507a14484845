// The control socket's request parser: every field checked, errors that name the field, the type
// it needs and what was sent.

#include "armlab/daemon/request.hpp"

#include <gtest/gtest.h>

namespace {

using armlab::daemon::parse_request;
using armlab::daemon::Request;

std::string error_of(std::string_view line) {
  const auto r = parse_request(line);
  return r ? std::string("(accepted)") : r.error().message;
}

TEST(ParseRequest, AcceptsEveryCommandWithItsField) {
  EXPECT_EQ(parse_request(R"({"command":"status"})")->command, Request::Command::kStatus);
  EXPECT_EQ(parse_request(R"({"command":"estop"})")->command, Request::Command::kEStop);
  const auto pose = parse_request(R"( {"name": "sleep", "command": "pose"} )");
  ASSERT_TRUE(pose.ok());
  EXPECT_EQ(pose->command, Request::Command::kPose);
  EXPECT_EQ(pose->pose, Request::Pose::kSleep);
  const auto grip = parse_request(R"({"command":"gripper","action":"close"})");
  ASSERT_TRUE(grip.ok());
  EXPECT_EQ(grip->gripper, Request::Gripper::kClose);
  const auto snap = parse_request(R"({"command":"snapshot","dir":"/tmp/s"})");
  ASSERT_TRUE(snap.ok());
  EXPECT_EQ(snap->snapshot_dir, "/tmp/s");
}

TEST(ParseRequest, TheTaskCommandsTakeTheirTaskAndNothingElse) {
  const auto run = parse_request(R"({"command":"task_run","task":"pick_n_stack"})");
  ASSERT_TRUE(run) << run.error().message;
  EXPECT_EQ(run->command, Request::Command::kTaskRun);
  EXPECT_EQ(run->task, "pick_n_stack");
  EXPECT_EQ(parse_request(R"({"command":"task_cancel"})")->command, Request::Command::kTaskCancel);
  EXPECT_EQ(parse_request(R"({"command":"stats"})")->command, Request::Command::kStats);
  EXPECT_NE(error_of(R"({"command":"task_run"})").find("field \"task\" is missing"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"command":"task_run","task":""})").find("armlabctl task list"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"command":"task_run","task":7})").find("got the number 7"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"command":"task_status","task":"x"})")
                .find("task_status takes only \"command\""),
            std::string::npos);
  EXPECT_NE(error_of(R"({"command":"task_rnu","task":"x"})").find("did you mean \"task_run\""),
            std::string::npos);
}

TEST(ParseRequest, AWronglyTypedFieldNamesTheFieldTheTypeItNeedsAndWhatWasSent) {
  EXPECT_EQ(error_of(R"({"command":"pose","name":5})"),
            "pose: field \"name\" needs a string, \"home\" or \"sleep\"; got the number 5");
  EXPECT_NE(error_of(R"({"command":5})").find("field \"command\" needs a string, one of status"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"command":"gripper","action":{"a":1}})").find("got the object {\"a\":1}"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"command":"snapshot","dir":[1]})").find("field \"dir\" needs a string"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"command":"pose"})").find("field \"name\" is missing"), std::string::npos);
  EXPECT_NE(error_of(R"({"command":"snapshot","dir":""})").find("the folder to write"),
            std::string::npos);
}

TEST(ParseRequest, DuplicateKeysAreRefusedAtAnyDepthNotLastWins) {
  EXPECT_NE(error_of(R"({"command":"status","command":"estop"})").find("duplicate key \"command\""),
            std::string::npos);
  EXPECT_NE(
      error_of(R"({"command":"pose","name":"home","name":"sleep"})").find("duplicate key \"name\""),
      std::string::npos);
  EXPECT_NE(error_of(R"({"command":"status","x":{"a":1,"a":2}})").find("duplicate key \"a\""),
            std::string::npos);
  // The same key in two different objects is not a duplicate (the request is refused for "x").
  EXPECT_EQ(error_of(R"({"command":"status","x":[{"a":1},{"a":2}]})").find("duplicate"),
            std::string::npos);
}

TEST(ParseRequest, UnknownCommandsAndFieldsAreRefusedWithTheNearestKnownOne) {
  EXPECT_NE(error_of(R"({"command":"statuss"})").find("did you mean \"status\""),
            std::string::npos);
  EXPECT_NE(error_of(R"({"command":"pose","nmae":"home"})")
                .find("unknown field \"nmae\" (did you mean \"name\"?)"),
            std::string::npos);
  EXPECT_NE(
      error_of(R"({"command":"status","verbose":true})").find("status takes only \"command\""),
      std::string::npos);
  EXPECT_NE(error_of(R"({"command":"pose","name":"hmoe"})").find("did you mean \"home\""),
            std::string::npos);
  EXPECT_NE(
      error_of(R"({"command":"gripper","action":"shut"})").find("the actions are open and close"),
      std::string::npos);
}

TEST(ParseRequest, NotAnObjectOrNotJsonOrTooDeepIsRefused) {
  EXPECT_NE(error_of("status").find("not JSON"), std::string::npos);
  EXPECT_NE(error_of("[1]").find("one JSON object per line"), std::string::npos);
  EXPECT_NE(error_of("\"x\"").find("got the string"), std::string::npos);
  EXPECT_NE(error_of(R"({"command":"status","x":[[[[[[[[[[1]]]]]]]]]]})").find("nested deeper"),
            std::string::npos);
  EXPECT_NE(error_of("{\"command\":\"st\xff\"}").find("not JSON"),
            std::string::npos);  // invalid UTF-8
}

TEST(ParseRequest, WhatWasSentIsCutShortInTheMessage) {
  const std::string long_name(5000, 'x');
  const std::string e = error_of(R"({"command":")" + long_name + "\"}");
  EXPECT_LT(e.size(), 400U) << e;  // (most of it the list of commands)
}

TEST(ParseRequest, MoveToTakesThreeFiniteMillimetresAndNothingElse) {
  const auto r = parse_request(R"({"command":"move_to","point_mm":[-120.5, 250, 80]})");
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->command, Request::Command::kMoveTo);
  EXPECT_DOUBLE_EQ(r->point_mm[0], -120.5);
  EXPECT_DOUBLE_EQ(r->point_mm[2], 80.0);
  EXPECT_TRUE(armlab::daemon::moves_the_arm(r->command));
  for (const char* bad : {R"({"command":"move_to"})", R"({"command":"move_to","point_mm":[1,2]})",
                          R"({"command":"move_to","point_mm":[1,2,"3"]})",
                          R"({"command":"move_to","point_mm":[1,2,2500]})",
                          R"({"command":"move_to","point_mm":{"x":1}})"}) {
    EXPECT_NE(error_of(bad).find("move_to: field \"point_mm\" needs"), std::string::npos)
        << bad << ": " << error_of(bad);
  }
  EXPECT_NE(error_of(R"({"command":"move_to","point_m":[1,2,3]})").find("did you mean"),
            std::string::npos);
}

}  // namespace
