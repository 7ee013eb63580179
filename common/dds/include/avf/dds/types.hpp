// The generated message types and their Fast DDS type supports, keyed by C++ type.
#pragma once

#include <avf/msg/Common.h>
#include <avf/msg/CommonPubSubTypes.h>
#include <avf/msg/Emg.h>
#include <avf/msg/EmgPubSubTypes.h>
#include <avf/msg/Fixture.h>
#include <avf/msg/FixturePubSubTypes.h>
#include <avf/msg/Path.h>
#include <avf/msg/PathPubSubTypes.h>
#include <avf/msg/Robot.h>
#include <avf/msg/RobotPubSubTypes.h>
#include <avf/msg/Session.h>
#include <avf/msg/SessionPubSubTypes.h>
#include <avf/msg/Sim.h>
#include <avf/msg/SimPubSubTypes.h>
#include <avf/msg/System.h>
#include <avf/msg/SystemPubSubTypes.h>

#include "avf/dds/topics.hpp"

namespace avf::dds {

// TypeSupportOf<T>::type is the generated PubSubType of message T; topic is its topic.
template <class T>
struct TopicOf;

#define AVF_BIND_TOPIC(Type, Info)                         \
  template <>                                              \
  struct TopicOf<avf::msg::Type> {                         \
    using pubsub = avf::msg::Type##PubSubType;             \
    static constexpr const topics::TopicInfo& info = topics::Info; \
  };

AVF_BIND_TOPIC(RobotState, kRobotState)
AVF_BIND_TOPIC(FixtureCommand, kFixtureCommand)
AVF_BIND_TOPIC(ForceBudget, kForceBudget)
AVF_BIND_TOPIC(FixtureState, kFixtureState)
AVF_BIND_TOPIC(FixtureParameters, kFixtureParameters)
AVF_BIND_TOPIC(Path, kPath)
AVF_BIND_TOPIC(PathLibraryIndex, kPathLibrary)
AVF_BIND_TOPIC(EmgFrame, kEmgFrame)
AVF_BIND_TOPIC(EmgDeviceStatus, kEmgDeviceStatus)
AVF_BIND_TOPIC(Activation, kActivation)
AVF_BIND_TOPIC(Calibration, kCalibration)
AVF_BIND_TOPIC(Pedal, kPedal)
AVF_BIND_TOPIC(SessionCommand, kSessionCommand)
AVF_BIND_TOPIC(CommandReply, kCommandReply)
AVF_BIND_TOPIC(SessionState, kSessionState)
AVF_BIND_TOPIC(Heartbeat, kHeartbeat)
AVF_BIND_TOPIC(Diagnostic, kDiagnostic)
AVF_BIND_TOPIC(HandWrench, kHandWrench)
AVF_BIND_TOPIC(MuscleDrive, kMuscleDrive)
#undef AVF_BIND_TOPIC

// Calls f.template operator()<T>() for the message type whose topic is `name`.
// Returns false if no topic has that name.
template <class F>
bool with_topic_type(std::string_view name, F&& f) {
#define AVF_TRY(Type)                                              \
  if (name == TopicOf<avf::msg::Type>::info.name) {                \
    f.template operator()<avf::msg::Type>();                       \
    return true;                                                   \
  }
  AVF_TRY(RobotState) AVF_TRY(FixtureCommand) AVF_TRY(ForceBudget) AVF_TRY(FixtureState)
  AVF_TRY(FixtureParameters) AVF_TRY(Path) AVF_TRY(PathLibraryIndex) AVF_TRY(EmgFrame) AVF_TRY(EmgDeviceStatus)
  AVF_TRY(Activation) AVF_TRY(Calibration) AVF_TRY(Pedal) AVF_TRY(SessionCommand)
  AVF_TRY(CommandReply) AVF_TRY(SessionState) AVF_TRY(Heartbeat) AVF_TRY(Diagnostic)
  AVF_TRY(HandWrench) AVF_TRY(MuscleDrive)
#undef AVF_TRY
  return false;
}

}  // namespace avf::dds
