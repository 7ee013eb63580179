// fields.hpp lists the members of every message by hand; the generated TypeObjects know
// them from the IDL. The two must agree, name by name and in order, or generic tools
// (vfctl echo/pub, the logger's columns) silently drop a field.
#include <gtest/gtest.h>

#include <avf/msg/CommonTypeObject.h>
#include <avf/msg/EmgTypeObject.h>
#include <avf/msg/FixtureTypeObject.h>
#include <avf/msg/PathTypeObject.h>
#include <avf/msg/RobotTypeObject.h>
#include <avf/msg/SessionTypeObject.h>
#include <avf/msg/SimTypeObject.h>
#include <avf/msg/SystemTypeObject.h>

#include <cmath>

#include "avf/dds/json.hpp"

namespace avf::dds {
namespace {

// The message from_json refuses `j` with, or "" when it is accepted.
template <class T>
std::string from_json_error(const nlohmann::json& j, T sample) {
  try {
    from_json(j, sample);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

struct NameCollector {
  std::vector<std::string> names;
  template <class F>
  void operator()(const char* key, F&) { names.emplace_back(key); }
};

// `get_object` runs after a sample exists: constructing a generated type registers its
// file's TypeObjects, and asking for one before that crashes Fast DDS 2.9 on types
// with sequences of structs.
template <class T, class GetObject>
void expect_fields_match(GetObject get_object) {
  T sample;
  const eprosima::fastrtps::types::TypeObject* object = get_object();
  ASSERT_NE(object, nullptr);
  std::vector<std::string> idl;
  for (const auto& m : object->complete().struct_type().member_seq()) idl.push_back(m.detail().name());
  NameCollector c;
  visit_fields(sample, c);
  EXPECT_EQ(c.names, idl) << "fields.hpp disagrees with the IDL of " << object->complete().struct_type().header().detail().type_name();
}

TEST(Fields, EveryTopicTypeMatchesItsIdl) {
  expect_fields_match<msg::RobotState>(msg::GetCompleteRobotStateObject);
  expect_fields_match<msg::FixtureCommand>(msg::GetCompleteFixtureCommandObject);
  expect_fields_match<msg::ForceBudget>(msg::GetCompleteForceBudgetObject);
  expect_fields_match<msg::FixtureState>(msg::GetCompleteFixtureStateObject);
  expect_fields_match<msg::FixtureParameters>(msg::GetCompleteFixtureParametersObject);
  expect_fields_match<msg::Path>(msg::GetCompletePathObject);
  expect_fields_match<msg::PathLibraryIndex>(msg::GetCompletePathLibraryIndexObject);
  expect_fields_match<msg::EmgFrame>(msg::GetCompleteEmgFrameObject);
  expect_fields_match<msg::EmgDeviceStatus>(msg::GetCompleteEmgDeviceStatusObject);
  expect_fields_match<msg::Activation>(msg::GetCompleteActivationObject);
  expect_fields_match<msg::Calibration>(msg::GetCompleteCalibrationObject);
  expect_fields_match<msg::Pedal>(msg::GetCompletePedalObject);
  expect_fields_match<msg::SessionCommand>(msg::GetCompleteSessionCommandObject);
  expect_fields_match<msg::CommandReply>(msg::GetCompleteCommandReplyObject);
  expect_fields_match<msg::SessionState>(msg::GetCompleteSessionStateObject);
  expect_fields_match<msg::Heartbeat>(msg::GetCompleteHeartbeatObject);
  expect_fields_match<msg::Diagnostic>(msg::GetCompleteDiagnosticObject);
  expect_fields_match<msg::HandWrench>(msg::GetCompleteHandWrenchObject);
  expect_fields_match<msg::MuscleDrive>(msg::GetCompleteMuscleDriveObject);
}

TEST(Fields, NestedTypesMatchTheirIdl) {
  expect_fields_match<msg::Counter>(msg::GetCompleteCounterObject);
  expect_fields_match<msg::PathSample>(msg::GetCompletePathSampleObject);
  expect_fields_match<msg::SplineControlPoint>(msg::GetCompleteSplineControlPointObject);
  expect_fields_match<msg::EmgSample>(msg::GetCompleteEmgSampleObject);
  expect_fields_match<msg::PathEntry>(msg::GetCompletePathEntryObject);
}

TEST(Json, RoundTripKeepsEveryValue) {
  msg::RobotState s;
  s.seq(42);
  s.stamp_ns(-7);
  s.mode(msg::ROBOT_MODE_SAFE);
  s.q()[7] = 0.125;
  s.tip_position({0.1, -0.2, 0.3});
  s.in_contact(true);
  const auto j = to_json(s);
  EXPECT_EQ(j["seq"], 42);
  EXPECT_EQ(j["mode"], 2);
  EXPECT_EQ(j["q"].size(), 8u);
  msg::RobotState back;
  from_json(j, back);
  EXPECT_EQ(back.seq(), 42u);
  EXPECT_EQ(back.stamp_ns(), -7);
  EXPECT_EQ(back.mode(), msg::ROBOT_MODE_SAFE);
  EXPECT_DOUBLE_EQ(back.q()[7], 0.125);
  EXPECT_DOUBLE_EQ(back.tip_position()[1], -0.2);
  EXPECT_TRUE(back.in_contact());
}

TEST(Json, SequencesStringsAndInt8) {
  msg::EmgFrame f;
  f.samples().resize(2);
  f.samples()[1].channel()[3] = -128;
  msg::Heartbeat hb;
  hb.name("robot-driver");
  hb.counters().resize(1);
  hb.counters()[0].name("late");
  hb.counters()[0].value(5);
  EXPECT_EQ(to_json(f)["samples"][1]["channel"][3], -128);
  const auto j = to_json(hb);
  EXPECT_EQ(j["name"], "robot-driver");
  msg::Heartbeat back;
  from_json(j, back);
  EXPECT_EQ(back.name().to_string(), "robot-driver");
  ASSERT_EQ(back.counters().size(), 1u);
  EXPECT_EQ(back.counters()[0].value(), 5);
}

TEST(Json, BadInputNamesTheField) {
  msg::Heartbeat hb;
  try {
    from_json(nlohmann::json::parse(R"({"pid": "abc"})"), hb);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("pid"), std::string::npos) << e.what();
  }
  EXPECT_THROW(from_json(nlohmann::json::parse(R"({"name": ")" + std::string(40, 'x') + "\"}"), hb),
               std::invalid_argument);  // longer than string<32>
  msg::RobotState s;
  EXPECT_THROW(from_json(nlohmann::json::parse(R"({"q": [1, 2]})"), s), std::invalid_argument);
}

// Issue 15, items 3 and 4: vfctl pub must not guess. A field the type lacks, an integer
// out of its field's range (-1 as a uint32 revision used to become 4294967295), an enum
// value beyond the IDL's, a fraction for an integer and a string for a flag are refused,
// naming the field.
TEST(Json, NoSilentGuesses) {
  auto error = [](const std::string& text, auto sample) { return from_json_error(nlohmann::json::parse(text), sample); };
  EXPECT_EQ(error(R"({"revision": -1})", msg::FixtureParameters{}),
            "revision: value -1 is negative for an unsigned field");
  EXPECT_EQ(error(R"({"revision": 4294967296})", msg::FixtureParameters{}),
            "revision: value 4294967296 is above the largest 4294967295");
  EXPECT_EQ(error(R"({"k_bb": 1})", msg::FixtureParameters{}),
            "unknown field 'k_bb' (the type's fields: vfctl echo shows them)");
  EXPECT_EQ(error(R"({"kind": 99})", msg::SessionCommand{}), "kind: value 99 is not one of the 15 values (0..14)");
  EXPECT_EQ(error(R"({"task": 1.5})", msg::SessionCommand{}), "task: expected an integer, got number 1.5");
  EXPECT_EQ(error(R"({"pressed": "yes"})", msg::Pedal{}), "pressed: expected true or false, got string");
  EXPECT_EQ(error(R"({"counters": [{"nme": "x"}]})", msg::Heartbeat{}),
            "counters[0]: unknown field 'counters[0].nme' (the type's fields: vfctl echo shows them)");
  EXPECT_EQ(error(R"({"revision": 7, "k_b": 1200.5, "shape": 2})", msg::FixtureParameters{}), "");
}

// Found by fuzz_topic_json (docs/reliability.md, Fuzzing, finding 4): a NUL in a string
// was accepted; Fast CDR writes a string up to its first NUL, so `vfctl pub` sent "a" for
// "a\u0000b" without a word (and fixed_string's assignment cut it there too). Refused,
// naming the field.
TEST(Json, AStringHoldingANulIsRefusedNamingTheField) {
  auto error = [](const std::string& text, auto sample) { return from_json_error(nlohmann::json::parse(text), sample); };
  EXPECT_EQ(error(R"({"text": "a\u0000b"})", msg::SessionCommand{}),
            "text: the string holds a NUL character (\\u0000) at offset 1: a DDS string ends at its first "
            "NUL, the reader would get only the 1 characters before it");
  EXPECT_NE(error(R"({"name": "robot\u0000driver"})", msg::Heartbeat{}).find("name: the string holds a NUL"),
            std::string::npos);
  EXPECT_NE(error(R"({"counters": [{"name": "\u0000"}]})", msg::Heartbeat{}).find("counters[0].name: the string holds a NUL"),
            std::string::npos);
  EXPECT_EQ(error(R"({"text": "a b"})", msg::SessionCommand{}), "");
}

// Found by fuzz_topic_json with AVF_FUZZ_STRICT_MESSAGES=1: an unknown key was quoted raw.
TEST(Json, AnUnknownKeyIsQuotedEscaped) {
  msg::Pedal pedal;
  try {
    from_json(nlohmann::json::parse("{\"k\x7f\xc3\xa9\": 1}"), pedal);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "unknown field 'k\\x7f\\xc3\\xa9' (the type's fields: vfctl echo shows them)");
  }
}

// Found by fuzz_topic_json (finding 5): a sequence longer than its IDL bound was accepted
// (the check compared with std::vector::max_size()) and `vfctl pub` failed in the writer
// ("write failed"). The bound is the IDL's, read from the generated TypeObject.
TEST(Json, ASequenceLongerThanItsIdlBoundIsRefusedNamingTheFieldAndTheBound) {
  auto error = [](const nlohmann::json& j, auto sample) { return from_json_error(j, sample); };
  auto samples = [](std::size_t n) {
    return nlohmann::json{{"samples", std::vector<nlohmann::json>(n, nlohmann::json::object())}};
  };
  EXPECT_EQ(error(samples(33), msg::EmgFrame{}),
            "samples: 33 elements, more than the 32 the IDL allows (sequence<..., 32>)");
  EXPECT_EQ(error(samples(32), msg::EmgFrame{}), "");
  nlohmann::json counters = {{"counters", std::vector<nlohmann::json>(33, nlohmann::json::object())}};
  EXPECT_EQ(error(counters, msg::Heartbeat{}),
            "counters: 33 elements, more than the 32 the IDL allows (sequence<..., 32>)");
  // A bound above 255 (another kind of TypeIdentifier in the TypeObject).
  EXPECT_EQ(error(nlohmann::json{{"knots", std::vector<double>(8193, 0.0)}}, msg::Path{}),
            "knots: 8193 elements, more than the 8192 the IDL allows (sequence<..., 8192>)");
  EXPECT_EQ(error(nlohmann::json{{"knots", std::vector<double>(8192, 0.0)}}, msg::Path{}), "");
}

// The bounds above are known only where the TypeObject of the topic's type is: every one.
TEST(Json, EveryTopicTypeHasItsIdlDescription) {
  for (const auto& topic : topics::kAll) {
    const bool known = with_topic_type(topic.name, [&]<class T>() {
      T sample;  // registers the TypeObjects of its IDL file
      const auto* id = eprosima::fastrtps::types::TypeObjectFactory::get_instance()->get_type_identifier(
          std::string(topic.type), true);
      EXPECT_NE(json_detail::idl_struct(id), nullptr) << topic.name;
    });
    EXPECT_TRUE(known) << topic.name;
  }
}

}  // namespace
}  // namespace avf::dds
