#include "armlab/servo_emulator/arm_servos.hpp"

#include <string>

#include "armlab/core/errors.hpp"
#include "armlab/dynamixel/control_table.hpp"
#include "armlab/servo_emulator/motor_plant.hpp"

namespace armlab::sim {
namespace {

class BorrowedPlant final : public ServoPlant {
 public:
  explicit BorrowedPlant(ServoPlant& plant) : plant_(plant) {}
  void step(const PlantCommand& command, double dt_s) override { plant_.step(command, dt_s); }
  PlantState state() const override { return plant_.state(); }

 private:
  ServoPlant& plant_;
};

ServoConfig config_for(const kinematics::ServoRef& ref, std::uint8_t baud,
                       const std::string& what) {
  const auto model = dynamixel::model_from_name(ref.model);
  if (!model) {
    throw ArmlabError("emulated arm: " + what + " servo ID " + std::to_string(ref.id) + " is a '" +
                      ref.model + "'; the emulator has XM430-W350 and XL430-W250");
  }
  if (ref.id < 0 || ref.id > dynamixel::kMaxServoId) {
    throw ArmlabError("emulated arm: " + what + " servo ID " + std::to_string(ref.id) +
                      " is outside 0..252");
  }
  ServoConfig c;
  c.model = *model;
  c.id = static_cast<std::uint8_t>(ref.id);
  c.baud_rate = baud;
  c.drive_mode = ref.reverse ? dynamixel::kDriveReverse : 0;
  return c;
}

}  // namespace

std::vector<ServoConfig> arm_servo_configs(const kinematics::RobotModel& model) {
  const auto baud = dynamixel::baud_register(static_cast<std::uint32_t>(model.bus.baud));
  if (!baud) {
    throw ArmlabError("emulated arm: bus.baud " + std::to_string(model.bus.baud) +
                      " is not an X430 baud rate (9600, 57600, 115200, 1000000, 2000000, 3000000, "
                      "4000000, 4500000)");
  }
  std::vector<ServoConfig> out;
  for (const kinematics::JointSpec& joint : model.joints) {
    out.push_back(config_for(joint.servo, *baud, joint.name));
    if (joint.shadow) {
      ServoConfig shadow = config_for(*joint.shadow, *baud, joint.name + " shadow");
      shadow.secondary_id = static_cast<std::uint8_t>(joint.servo.id);
      out.push_back(shadow);
    }
  }
  out.push_back(config_for(model.gripper.servo, *baud, "gripper"));
  return out;
}

void add_arm_servos(ServoBus& bus, const kinematics::RobotModel& model,
                    const PlantFactory& plant_for) {
  const std::vector<ServoConfig> configs = arm_servo_configs(model);
  // A joint's servo and its shadow turn one shaft (the shadow's config follows its joint's).
  std::shared_ptr<SharedShaft> shaft;
  std::uint8_t shaft_drive_mode = 0;
  for (std::size_t i = 0; i < configs.size(); ++i) {
    const ServoConfig& c = configs[i];
    std::unique_ptr<ServoPlant> plant = plant_for ? plant_for(c) : nullptr;
    const bool has_shadow = i + 1 < configs.size() && configs[i + 1].secondary_id == c.id;
    const bool is_shadow = c.secondary_id != 255 && shaft != nullptr;
    if (!plant && has_shadow) {
      shaft = SharedShaft::make();
      shaft_drive_mode = c.drive_mode;
      plant = shaft->attach(MotorPlantConfig::for_model(c.model, c.supply_voltage_v));
    } else if (!plant && is_shadow) {
      // A mirrored mount: the shadow's reverse bit differs from its joint's, its shaft turns the
      // other way.
      const bool mirrored = ((c.drive_mode ^ shaft_drive_mode) & dynamixel::kDriveReverse) != 0;
      plant = shaft->attach(MotorPlantConfig::for_model(c.model, c.supply_voltage_v),
                            mirrored ? -1.0 : 1.0);
    }
    if (!has_shadow && !is_shadow) shaft.reset();
    bus.add(c, std::move(plant));
  }
}

std::unique_ptr<ServoPlant> borrow_plant(ServoPlant& plant) {
  return std::make_unique<BorrowedPlant>(plant);
}

}  // namespace armlab::sim
