# Emulated X430 servos behind a bus (memory link or pty). No MuJoCo, OpenCV or AprilTag: the arm's and
# the bus's tests link this alone; the world drives the motors through ServoPlant.
armlab_module(NAME servo_emulator
  SOURCES x430_firmware.cpp servo_profile.cpp motor_plant.cpp x430_servo.cpp
          faults.cpp servo_bus.cpp memory_servo_link.cpp pty_server.cpp tty_speed.cpp arm_servos.cpp
  DEPS armlab::dynamixel armlab::kinematics Threads::Threads)
