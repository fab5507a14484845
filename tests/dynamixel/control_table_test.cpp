#include "armlab/dynamixel/control_table.hpp"

#include <gtest/gtest.h>

namespace armlab::dynamixel {
namespace {

TEST(ControlTable, FindsItemsByNameInAnySpelling) {
  for (const char* name : {"Goal Position", "goal_position", "GOAL-POSITION"}) {
    const ControlItem* item = find_item(name, Model::kXm430W350);
    ASSERT_NE(item, nullptr) << name;
    EXPECT_EQ(item->address, 116);
    EXPECT_EQ(item->size, 4);
    EXPECT_TRUE(item->is_signed);
    EXPECT_EQ(item->area, Area::kRam);
    EXPECT_TRUE(item->writable());
  }
  EXPECT_EQ(find_item("goal positon", Model::kXm430W350), nullptr);
  EXPECT_EQ(nearest_item_name("goal positon"), "Goal Position");
}

TEST(ControlTable, Address126IsCurrentOnTheXmAndLoadOnTheXl) {
  const ControlItem* xm = find_item(std::uint16_t{126}, Model::kXm430W350);
  const ControlItem* xl = find_item(std::uint16_t{126}, Model::kXl430W250);
  ASSERT_NE(xm, nullptr);
  ASSERT_NE(xl, nullptr);
  EXPECT_EQ(xm->name, "Present Current");
  EXPECT_EQ(xl->name, "Present Load");
  EXPECT_EQ(find_item("Present Current", Model::kXl430W250), nullptr);
}

TEST(ControlTable, CurrentItemsExistOnlyOnTheXm) {
  EXPECT_NE(find_item("Current Limit", Model::kXm430W350), nullptr);
  EXPECT_EQ(find_item("Current Limit", Model::kXl430W250), nullptr);
  EXPECT_EQ(find_item("Goal Current", Model::kXl430W250), nullptr);
  EXPECT_FALSE(mode_available(OperatingMode::kCurrent, Model::kXl430W250));
  EXPECT_TRUE(mode_available(OperatingMode::kCurrentBasedPosition, Model::kXm430W350));
  EXPECT_TRUE(mode_available(OperatingMode::kPwm, Model::kXl430W250));
}

TEST(ControlTable, EepromAndReadOnlyItemsAreMarked) {
  const ControlItem* id = find_item("ID", Model::kXl430W250);
  ASSERT_NE(id, nullptr);
  EXPECT_EQ(id->area, Area::kEeprom);
  EXPECT_TRUE(id->writable());
  const ControlItem* model = find_item(reg::kModelNumber, Model::kXl430W250);
  ASSERT_NE(model, nullptr);
  EXPECT_FALSE(model->writable());
  const ControlItem* hw = find_item(reg::kHardwareErrorStatus, Model::kXm430W350);
  ASSERT_NE(hw, nullptr);
  EXPECT_FALSE(hw->writable());
  EXPECT_EQ(hw->area, Area::kRam);
  for (const ControlItem& item : control_table()) {
    EXPECT_EQ(item.area == Area::kEeprom, item.address < reg::kEepromEnd) << item.name;
  }
}

TEST(ControlTable, TheStateReadCoversCurrentVelocityAndPosition) {
  const auto* cur = find_item(reg::kPresentCurrent, Model::kXm430W350);
  const auto* pos = find_item(reg::kPresentPosition, Model::kXm430W350);
  ASSERT_NE(cur, nullptr);
  ASSERT_NE(pos, nullptr);
  EXPECT_EQ(reg::kStateReadAddress, cur->address);
  EXPECT_EQ(reg::kStateReadAddress + reg::kStateReadLength, pos->end());
}

TEST(ControlTable, ItemsDoNotOverlapOnEitherModel) {
  for (Model m : {Model::kXm430W350, Model::kXl430W250}) {
    std::uint16_t end = 0;
    for (const ControlItem& item : control_table()) {
      if (!item.available_on(m)) continue;
      EXPECT_GE(item.address, end) << item.name;
      end = item.end();
    }
  }
}

TEST(ControlTable, DecodesSignedValues) {
  const auto* vel = find_item("Present Velocity", Model::kXm430W350);
  const std::uint8_t minus_two[] = {0xFE, 0xFF, 0xFF, 0xFF};
  EXPECT_EQ(decode_item(*vel, minus_two), -2);
  const auto* wd = find_item("Bus Watchdog", Model::kXm430W350);
  const std::uint8_t tripped[] = {0xFF};
  EXPECT_EQ(decode_item(*wd, tripped), -1);
  const auto* volt = find_item("Present Input Voltage", Model::kXm430W350);
  const std::uint8_t v120[] = {120, 0};
  EXPECT_EQ(decode_item(*volt, v120), 120);
}

TEST(ControlTable, ModelsAndBaudRates) {
  EXPECT_EQ(model_from_number(1020), Model::kXm430W350);
  EXPECT_EQ(model_from_number(1060), Model::kXl430W250);
  EXPECT_FALSE(model_from_number(1030).has_value());
  EXPECT_EQ(model_name(std::uint16_t{1060}), "XL430-W250");
  EXPECT_EQ(model_from_name("xm430-w350"), Model::kXm430W350);
  EXPECT_EQ(baud_from_register(3), 1000000u);
  EXPECT_EQ(baud_from_register(1), 57600u);
  EXPECT_EQ(baud_from_register(8), 0u);
  EXPECT_EQ(baud_register(4500000), 7);
  EXPECT_FALSE(baud_register(12345).has_value());
}

}  // namespace
}  // namespace armlab::dynamixel
