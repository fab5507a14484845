#pragma once
// The emulated arm's servos, from the robot model (config/rx200.yaml): each joint's servo with
// its ID, model and Drive Mode reverse bit, the shoulder's shadow (its own ID, Secondary ID = the
// shoulder's ID, so it follows every write to the shoulder and never answers one), the gripper,
// all at the bus baud rate. Everything else is as the servos leave the factory (Return Delay Time
// 250, position mode, limits 0..4095, torque off): the arm's start-up has to set them, as it does
// on the real arm.
//
// Set-up only (allocates; throws ArmlabError on a model name or baud rate the servos do not have).

#include <functional>
#include <memory>
#include <vector>

#include "armlab/kinematics/robot_model.hpp"
#include "armlab/servo_emulator/servo_bus.hpp"

namespace armlab::sim {

std::vector<ServoConfig> arm_servo_configs(const kinematics::RobotModel& model);

// Adds the arm's servos to `bus`. `plant_for(config)` gives each servo its plant (a MuJoCo joint,
// say); without it, or when it returns nullptr, the servo drives its built-in motor model, and a
// joint's servo and its shadow drive one SharedShaft (motor_plant.hpp): commanding one alone
// makes them fight, as on the arm.
using PlantFactory = std::function<std::unique_ptr<ServoPlant>(const ServoConfig& config)>;
void add_arm_servos(ServoBus& bus, const kinematics::RobotModel& model,
                    const PlantFactory& plant_for = {});

// A plant owned elsewhere (the world keeps its joints' plants), handed to a servo that takes
// ownership of what it drives. `plant` must outlive the servo.
std::unique_ptr<ServoPlant> borrow_plant(ServoPlant& plant);

}  // namespace armlab::sim
