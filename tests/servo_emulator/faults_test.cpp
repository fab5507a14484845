#include "armlab/servo_emulator/faults.hpp"

#include <gtest/gtest.h>

#include "armlab/dynamixel/protocol.hpp"

namespace armlab::sim {
namespace {

TEST(Faults, ParsesEveryKey) {
  const Result<FaultConfig> r = parse_faults(
      "drop=1%, "
      "corrupt=0.02,corrupt_byte=0.3%,corrupt_requests=0.5%,delay=2%:5ms,hwerror=7:overload@3s,"
      "unplug=10s:1.5s,seed=9");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const FaultConfig& f = *r;
  EXPECT_DOUBLE_EQ(f.drop_reply_fraction, 0.01);
  EXPECT_DOUBLE_EQ(f.corrupt_reply_fraction, 0.02);
  EXPECT_DOUBLE_EQ(f.corrupt_byte_fraction, 0.003);
  EXPECT_DOUBLE_EQ(f.corrupt_request_byte_fraction, 0.005);
  EXPECT_DOUBLE_EQ(f.delay_reply_fraction, 0.02);
  EXPECT_DOUBLE_EQ(f.delay_s, 0.005);
  ASSERT_TRUE(f.hardware_error.has_value());
  EXPECT_EQ(f.hardware_error->id, 7);
  EXPECT_EQ(f.hardware_error->bits, dynamixel::kHwOverload);
  EXPECT_DOUBLE_EQ(f.hardware_error->at_s, 3.0);
  ASSERT_TRUE(f.unplug.has_value());
  EXPECT_DOUBLE_EQ(f.unplug->at_s, 10.0);
  EXPECT_DOUBLE_EQ(f.unplug->duration_s, 1.5);
  EXPECT_EQ(f.seed, 9u);
  EXPECT_TRUE(f.any());
  const Result<FaultConfig> again = parse_faults(f.describe());
  ASSERT_TRUE(again.ok()) << f.describe() << ": " << again.error().message;
  EXPECT_EQ(again->describe(), f.describe());
}

TEST(Faults, EmptyMeansNone) {
  const Result<FaultConfig> r = parse_faults("");
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->any());
  EXPECT_EQ(r->describe(), "none");
}

TEST(Faults, ErrorsNameTheItemAndWhatIsAccepted) {
  Result<FaultConfig> r = parse_faults("drop=150%");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("drop"), std::string::npos);
  EXPECT_NE(r.error().message.find("0..1"), std::string::npos);
  r = parse_faults("dorp=1%");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("unknown key 'dorp'"), std::string::npos);
  r = parse_faults("hwerror=7:melted");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("overload"), std::string::npos);
  r = parse_faults("delay=5ms");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("FRACTION:TIME"), std::string::npos);
  r = parse_faults("unplug=3 parsecs:1s");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("unplug"), std::string::npos);
}

}  // namespace
}  // namespace armlab::sim
