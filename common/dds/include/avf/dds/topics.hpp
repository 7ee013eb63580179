// Every DDS topic of the system, in one place: name, type and QoS profile.
// docs/topics.md documents rate and publisher of each; a test checks the two agree.
#pragma once

#include <array>
#include <string_view>

namespace avf::topics {

// QoS profile names in configs/qos/avf_qos.xml (the four classes of ARCHITECTURE.md;
// command is control with a liveliness lease, for the one topic robot-driver's lockstep
// watchdog needs it on).
inline constexpr std::string_view kQosControl = "control";
inline constexpr std::string_view kQosCommand = "command";
inline constexpr std::string_view kQosStream = "stream";
inline constexpr std::string_view kQosLatched = "latched";
inline constexpr std::string_view kQosTelemetry = "telemetry";

struct TopicInfo {
  std::string_view name;      // DDS topic name
  std::string_view type;      // DDS type name (as registered by the generated code)
  std::string_view qos;       // QoS profile name
};

inline constexpr TopicInfo kRobotState{"avf/robot_state", "avf::msg::RobotState", kQosControl};
inline constexpr TopicInfo kFixtureCommand{"avf/fixture_command", "avf::msg::FixtureCommand", kQosCommand};
inline constexpr TopicInfo kForceBudget{"avf/force_budget", "avf::msg::ForceBudget", kQosLatched};
inline constexpr TopicInfo kFixtureState{"avf/fixture_state", "avf::msg::FixtureState", kQosTelemetry};
inline constexpr TopicInfo kFixtureParameters{"avf/fixture_parameters", "avf::msg::FixtureParameters", kQosLatched};
inline constexpr TopicInfo kPath{"avf/path", "avf::msg::Path", kQosLatched};
inline constexpr TopicInfo kPathLibrary{"avf/path_library", "avf::msg::PathLibraryIndex", kQosLatched};
inline constexpr TopicInfo kEmgFrame{"avf/emg_frame", "avf::msg::EmgFrame", kQosStream};
inline constexpr TopicInfo kEmgDeviceStatus{"avf/emg_device_status", "avf::msg::EmgDeviceStatus", kQosTelemetry};
inline constexpr TopicInfo kActivation{"avf/activation", "avf::msg::Activation", kQosStream};
inline constexpr TopicInfo kCalibration{"avf/calibration", "avf::msg::Calibration", kQosLatched};
inline constexpr TopicInfo kPedal{"avf/pedal", "avf::msg::Pedal", kQosStream};
inline constexpr TopicInfo kSessionCommand{"avf/session_command", "avf::msg::SessionCommand", kQosStream};
inline constexpr TopicInfo kCommandReply{"avf/command_reply", "avf::msg::CommandReply", kQosStream};
inline constexpr TopicInfo kSessionState{"avf/session_state", "avf::msg::SessionState", kQosLatched};
inline constexpr TopicInfo kHeartbeat{"avf/heartbeat", "avf::msg::Heartbeat", kQosTelemetry};
inline constexpr TopicInfo kDiagnostic{"avf/diagnostic", "avf::msg::Diagnostic", kQosTelemetry};
inline constexpr TopicInfo kHandWrench{"avf/sim/hand_wrench", "avf::msg::HandWrench", kQosControl};
inline constexpr TopicInfo kMuscleDrive{"avf/sim/muscle_drive", "avf::msg::MuscleDrive", kQosStream};

inline constexpr std::array kAll{
    kRobotState, kFixtureCommand, kForceBudget, kFixtureState, kFixtureParameters, kPath, kPathLibrary,
    kEmgFrame, kEmgDeviceStatus, kActivation, kCalibration, kPedal,
    kSessionCommand, kCommandReply, kSessionState, kHeartbeat, kDiagnostic,
    kHandWrench, kMuscleDrive};

}  // namespace avf::topics
