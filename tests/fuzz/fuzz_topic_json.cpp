// libFuzzer target: `vfctl pub TOPIC JSON`, every topic type: the JSON text parsed and
// converted by dds::from_json (common/dds/json.hpp) into the message, then serialised by
// the type's Fast DDS type support as the writer would, and read back.
//
// Input: [topic: u8][the JSON sample]. The first byte picks topics::kAll[byte % size]
// (the order of common/dds/topics.hpp); dds::with_topic_type gives the type. Seeds
// (corpus/topic_json/): for every topic its default sample (to_json) and a filled one,
// written by make_fuzz_seeds.
//
// Properties: a sample from_json accepts is one the writer can send: its serialised size
// is within the type's maximum (m_typeSize, from the IDL's string and sequence bounds;
// not checked for SessionCommand, whose text is unbounded), it serialises, and it
// deserialises to the same JSON. Expected errors:
// nlohmann's exceptions from parse (not JSON: vfctl says "bad sample"), and
// std::invalid_argument (from_json, naming the field). Anything else escapes: a finding.
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>

#include "avf/dds/json.hpp"
#include "avf/dds/topics.hpp"
#include "avf/dds/types.hpp"
#include "fuzz_util.hpp"

namespace {

template <class T>
void publish(const nlohmann::json& j, std::string_view topic) {
  T sample;
  try {
    avf::dds::from_json(j, sample);
  } catch (const std::invalid_argument& e) {
    avf::fuzz::check_message(e.what());
    return;
  }
  typename avf::dds::TopicOf<T>::pubsub type;
  const std::uint32_t size = type.getSerializedSizeProvider(&sample)();
  // Fast DDS's is_bounded() is false for any type with a sequence, bounded or not, so the
  // one type with an unbounded member (idl/Session.idl: SessionCommand.text) is named.
  if constexpr (!std::is_same_v<T, avf::msg::SessionCommand>) {
    AVF_FUZZ_CHECK(size <= type.m_typeSize,
                   std::string(topic) + ": from_json accepted a sample of " + std::to_string(size) +
                       " bytes, the type's bound is " + std::to_string(type.m_typeSize));
  }
  eprosima::fastrtps::rtps::SerializedPayload_t payload(std::max(size, type.m_typeSize));
  AVF_FUZZ_CHECK(type.serialize(&sample, &payload), std::string(topic) + ": serialize failed");
  T back;
  AVF_FUZZ_CHECK(type.deserialize(&payload, &back), std::string(topic) + ": deserialize failed");
  AVF_FUZZ_CHECK(avf::dds::to_json(back).dump() == avf::dds::to_json(sample).dump(),
                 std::string(topic) + ": the sample read back differs");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const auto& topic = avf::topics::kAll[data[0] % avf::topics::kAll.size()];
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(data + 1, data + size);
  } catch (const nlohmann::json::exception&) {  // parse_error; out_of_range for 1e400
    return 0;  // vfctl pub: "bad sample", exit 2
  }
  const bool known = avf::dds::with_topic_type(topic.name, [&]<class T>() { publish<T>(j, topic.name); });
  AVF_FUZZ_CHECK(known, std::string(topic.name) + " has no type");
  return 0;
}
