#include "avf/dds/participant.hpp"

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <cstdlib>

namespace avf::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

void load_profiles(const std::filesystem::path& file) {
  static std::mutex m;
  static bool loaded = false;
  std::lock_guard lock(m);
  if (loaded) return;
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  if (!file.empty()) {
    if (!std::filesystem::exists(file)) {
      throw DdsError("QoS profiles file " + file.string() + " does not exist");
    }
    if (factory->load_XML_profiles_file(file.string()) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("QoS profiles file " + file.string() + " could not be parsed");
    }
  } else {
    const char* env = std::getenv("FASTDDS_DEFAULT_PROFILES_FILE");
    if (env == nullptr) env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
    if (env == nullptr || *env == '\0') {
      throw DdsError(
          "no QoS profiles: set dds.profiles_file in the configuration or "
          "FASTDDS_DEFAULT_PROFILES_FILE (configs/qos/avf_qos.xml)");
    }
    if (!std::filesystem::exists(env)) {
      throw DdsError(std::string("FASTDDS_DEFAULT_PROFILES_FILE=") + env + " does not exist");
    }
    // Fast DDS 2.9 itself only reads FASTRTPS_DEFAULT_PROFILES_FILE: load the file by name.
    if (factory->load_XML_profiles_file(env) != ReturnCode_t::RETCODE_OK) {
      throw DdsError(std::string("QoS profiles file ") + env + " could not be parsed");
    }
  }
  loaded = true;
}

Participant::Participant(const ParticipantOptions& o) : domain_id_(o.domain_id) {
  load_profiles(o.profiles_file);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(o.participant_profile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw DdsError("participant profile '" + o.participant_profile +
                   "' not found in the QoS profiles");
  }
  qos.name(o.name);
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(o.domain_id), qos);
  if (participant_ == nullptr) {
    throw DdsError("cannot create a DDS participant on domain " + std::to_string(o.domain_id));
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    factory->delete_participant(participant_);
    throw DdsError("cannot create a DDS publisher/subscriber");
  }
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic& Participant::topic(const topics::TopicInfo& info, fdds::TopicDataType* type) {
  // No type description in discovery. Fast DDS 2.9 crashes
  // (TypeObjectFactory::get_sequence_identifier) when it receives the TypeObject of a
  // type with bounded sequences of structs from another participant, and its
  // TypeInformation is in a pre-1.3 format that Cyclone DDS rejects together with the
  // whole endpoint announcement. Types match by name; external tools build them from
  // the installed IDL (docs/external-tools.md). The TypeObjects stay registered in
  // process (fastddsgen -typeobject) for tools that introspect the types.
  type->auto_fill_type_object(false);
  type->auto_fill_type_information(false);
  fdds::TypeSupport support(type);  // owns `type` from here on
  std::lock_guard lock(mutex_);
  if (auto it = topics_.find(info.name); it != topics_.end()) return *it->second;
  if (participant_->find_type(std::string(info.type)).empty()) {
    if (support.get_type_name() != info.type) {
      throw DdsError("type " + support.get_type_name() + " does not match topic " +
                     std::string(info.name) + " (" + std::string(info.type) + ")");
    }
    if (support.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw DdsError("cannot register type " + std::string(info.type));
    }
  }
  auto* t = participant_->create_topic(std::string(info.name), std::string(info.type),
                                       fdds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw DdsError("cannot create topic " + std::string(info.name));
  topics_.emplace(std::string(info.name), t);
  return *t;
}

namespace detail {

fdds::DataWriter* make_writer(Participant& p, const topics::TopicInfo& info,
                              fdds::TopicDataType* type) {
  auto& topic = p.topic(info, type);
  auto* w = p.publisher().create_datawriter_with_profile(&topic, std::string(info.qos));
  if (w == nullptr) {
    throw DdsError("cannot create a writer on " + std::string(info.name) +
                   " with QoS profile '" + std::string(info.qos) + "'");
  }
  return w;
}

fdds::DataReader* make_reader(Participant& p, const topics::TopicInfo& info,
                              fdds::TopicDataType* type, fdds::DataReaderListener* l) {
  auto& topic = p.topic(info, type);
  auto* r = p.subscriber().create_datareader_with_profile(&topic, std::string(info.qos), l,
                                                          fdds::StatusMask::data_available() << fdds::StatusMask::subscription_matched());
  if (r == nullptr) {
    throw DdsError("cannot create a reader on " + std::string(info.name) +
                   " with QoS profile '" + std::string(info.qos) + "'");
  }
  return r;
}

}  // namespace detail
}  // namespace avf::dds
