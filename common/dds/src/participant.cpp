#include "avf/dds/participant.hpp"

#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <arpa/inet.h>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastrtps/attributes/PublisherAttributes.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/attributes/SubscriberAttributes.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <tinyxml2.h>

#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>
#include <string_view>

#include "avf/dds/ports.hpp"
#include "avf/dds/security.hpp"
#include "avf/dds/topics.hpp"

namespace avf::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

// Printable ASCII of `text` (at most `max` characters), other bytes as \xNN: file names
// and Fast DDS's messages about a file may carry anything.
std::string printable(std::string_view text, std::size_t max = 240) {
  std::string out;
  for (std::size_t i = 0; i < text.size() && i < max; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    }
  }
  if (text.size() > max) out += "...";
  return out;
}

// The profiles file the process loads: `file`, else the environment. Sets `path` and
// `named` (how the file was named, for messages) or returns why there is none.
std::string resolve_profiles_file(const std::filesystem::path& file, std::string& path, std::string& named) {
  if (!file.empty()) {
    path = file.string();
    named = printable(path, 400);
    return "";
  }
  for (const char* var : {"FASTDDS_DEFAULT_PROFILES_FILE", "FASTRTPS_DEFAULT_PROFILES_FILE"}) {
    const char* env = std::getenv(var);
    if (env != nullptr && *env != '\0') {
      path = env;
      named = std::string(var) + "=" + printable(path, 400);
      return "";
    }
  }
  return "no QoS profiles: set dds.profiles_file in the configuration or FASTDDS_DEFAULT_PROFILES_FILE "
         "(configs/qos/avf_qos.xml)";
}

// Fast DDS's XML loader says what it refused only in its log: its errors, collected while it
// loads (the first few; the rest repeat them for every enclosing element).
class LoaderErrors final : public fdds::LogConsumer {
 public:
  explicit LoaderErrors(std::shared_ptr<std::vector<std::string>> into) : into_(std::move(into)) {}
  void Consume(const fdds::Log::Entry& e) override {
    if (e.kind != fdds::Log::Kind::Error || into_->size() >= 8) return;
    // Its summary lines name only the file, which the message names already.
    if (e.message.rfind("Error parsing '", 0) == 0 || e.message.rfind("Problem loading XML file", 0) == 0) return;
    into_->push_back(printable(e.message, 160));
  }

 private:
  std::shared_ptr<std::vector<std::string>> into_;
};

std::mutex g_profiles_mutex;
bool g_profiles_loaded = false;

// Fast DDS's errors while one entity is created, for the exception that says why it was
// not (a refused certificate, a topic the permissions do not grant): the middleware
// returns only nullptr and says the reason in its log. What other threads log meanwhile
// still reaches stderr as it would have.
class CreationErrors final : public fdds::LogConsumer {
 public:
  explicit CreationErrors(std::shared_ptr<std::vector<std::string>> into) : into_(std::move(into)) {}
  void Consume(const fdds::Log::Entry& e) override {
    if (e.kind == fdds::Log::Kind::Error && into_->size() < 8) into_->push_back(printable(e.message, 200));
    stderr_.Consume(e);
  }

 private:
  std::shared_ptr<std::vector<std::string>> into_;
  fdds::StdoutErrConsumer stderr_;
};

std::mutex g_capture_mutex;

// Runs `create`; only if it fails (nullptr), runs it again with Fast DDS's errors
// collected, and returns that result with, through `why`, the first few errors ("" if
// none). A refusal (a certificate, a permission) repeats itself; a creation that works
// never touches the process's log consumers, which other threads use meanwhile.
template <class F>
auto with_errors_captured(F&& create, std::string& why) {
  why.clear();
  if (auto result = create(); result != nullptr) return result;
  std::lock_guard lock(g_capture_mutex);
  auto errors = std::make_shared<std::vector<std::string>>();
  fdds::Log::ClearConsumers();
  fdds::Log::RegisterConsumer(std::make_unique<CreationErrors>(errors));
  auto result = create();
  fdds::Log::Flush();
  fdds::Log::Reset();
  for (std::size_t i = 0; i < errors->size() && i < 3; ++i) why += (i ? "; " : "") + (*errors)[i];
  return result;
}

// Loads `path` into Fast DDS (under g_profiles_mutex). Returns "" or why not, with the line
// for malformed XML and Fast DDS's own words for what it refuses in well-formed XML.
std::string load_profiles_locked(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return "the file does not exist";
  if (std::filesystem::is_directory(path, ec)) return "a directory, not a QoS profiles file";
  tinyxml2::XMLDocument doc;
  if (const tinyxml2::XMLError rc = doc.LoadFile(path.c_str()); rc != tinyxml2::XML_SUCCESS) {
    if (rc == tinyxml2::XML_ERROR_FILE_COULD_NOT_BE_OPENED || rc == tinyxml2::XML_ERROR_FILE_NOT_FOUND ||
        rc == tinyxml2::XML_ERROR_FILE_READ_ERROR)
      return "the file cannot be read";
    return "line " + std::to_string(doc.ErrorLineNum()) + ": not well-formed XML (" +
           tinyxml2::XMLDocument::ErrorIDToName(rc) + ")";
  }
  auto errors = std::make_shared<std::vector<std::string>>();
  fdds::Log::ClearConsumers();
  fdds::Log::RegisterConsumer(std::make_unique<LoaderErrors>(errors));
  const ReturnCode_t rc = fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path);
  fdds::Log::Flush();
  fdds::Log::Reset();  // Fast DDS's default consumer again
  if (rc == ReturnCode_t::RETCODE_OK) return "";
  std::string why = "Fast DDS's XML loader refused it";
  for (std::size_t i = 0; i < errors->size() && i < 3; ++i) why += (i ? "; " : ": ") + (*errors)[i];
  return why;
}

}  // namespace

void load_profiles(const std::filesystem::path& file) {
  std::string path, named;
  if (std::string why = resolve_profiles_file(file, path, named); !why.empty()) throw DdsError(why);
  std::lock_guard lock(g_profiles_mutex);
  if (g_profiles_loaded) return;
  if (std::string why = load_profiles_locked(path); !why.empty())
    throw DdsError("QoS profiles file " + named + ": " + why);
  g_profiles_loaded = true;
}

std::vector<ProfileProblem> check_profiles(const std::filesystem::path& file, const std::string& participant_profile) {
  std::string path, named;
  if (std::string why = resolve_profiles_file(file, path, named); !why.empty()) return {{false, why}};
  {
    std::lock_guard lock(g_profiles_mutex);
    if (!g_profiles_loaded) {
      if (std::string why = load_profiles_locked(path); !why.empty()) return {{false, named + ": " + why}};
      g_profiles_loaded = true;
    }
  }
  std::vector<ProfileProblem> problems;
  // Every QoS class a topic is created with (topics.hpp kQos*), as writer and as reader:
  // without one, creating that topic's first writer or reader fails mid-start.
  std::set<std::string_view> classes;
  for (const topics::TopicInfo& t : topics::kAll) classes.insert(t.qos);
  namespace xml = eprosima::fastrtps::xmlparser;
  // Data sharing (Fast DDS's default, AUTO, when a profile says nothing) lets a killed
  // reader take its writer down: the writer locks a mutex in the reader's notification
  // segment on every write and ends in std::terminate when a dead reader held it
  // (docs/topics.md, Transport). Robot-driver writes RobotState to every process.
  std::string missing, sharing;
  const auto add = [](std::string& list, const char* element, const std::string& name) {
    list += std::string(list.empty() ? "" : ", ") + "<" + element + " profile_name=\"" + name + "\">";
  };
  for (std::string_view c : classes) {
    eprosima::fastrtps::PublisherAttributes writer;
    eprosima::fastrtps::SubscriberAttributes reader;
    const std::string name(c);
    if (xml::XMLProfileManager::fillPublisherAttributes(name, writer, false) != xml::XMLP_ret::XML_OK)
      add(missing, "data_writer", name);
    else if (writer.qos.data_sharing.kind() != fdds::OFF)
      add(sharing, "data_writer", name);
    if (xml::XMLProfileManager::fillSubscriberAttributes(name, reader, false) != xml::XMLP_ret::XML_OK)
      add(missing, "data_reader", name);
    else if (reader.qos.data_sharing.kind() != fdds::OFF)
      add(sharing, "data_reader", name);
  }
  if (!missing.empty()) {
    problems.push_back({false, named + ": no " + missing +
                                   " (every QoS class the topics use needs a data_writer and a data_reader profile)"});
  }
  if (!sharing.empty()) {
    problems.push_back({false, named + ": " + sharing +
                                   " must set <data_sharing><kind>OFF</kind></data_sharing> (a killed reader could"
                                   " end its writer, robot-driver included: docs/topics.md, Transport)"});
  }
  fdds::DomainParticipantQos qos;
  if (fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(participant_profile, qos) !=
      ReturnCode_t::RETCODE_OK) {
    problems.push_back({true, "no <participant profile_name=\"" + printable(participant_profile, 80) + "\"> in " + named});
  }
  return problems;
}

std::vector<std::string> parse_peers(const std::string& list) {
  std::vector<std::string> peers;
  if (list.empty()) return peers;
  for (std::size_t start = 0;;) {
    const std::size_t comma = list.find(',', start);
    std::string item = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    item.erase(0, item.find_first_not_of(' '));
    item.erase(item.find_last_not_of(' ') + 1);
    peers.push_back(std::move(item));
    if (comma == std::string::npos) return peers;
    start = comma + 1;
  }
}

std::vector<std::string> check_discovery(const ParticipantOptions& o) {
  std::vector<std::string> problems;
  for (const std::string& a : o.peers) {
    in_addr addr{};
    if (inet_pton(AF_INET, a.c_str(), &addr) != 1)
      problems.push_back("peer '" + printable(a, 64) + "' is not an IPv4 address (a.b.c.d)");
  }
  if (!o.discovery_server.empty()) {
    eprosima::fastdds::rtps::RemoteServerList_t servers;
    if (!eprosima::fastdds::rtps::load_environment_server_info(o.discovery_server, servers))
      problems.push_back("discovery server '" + printable(o.discovery_server, 120) +
                         "' is not a list of IP:PORT separated by ';'");
    if (o.security.enabled)
      problems.push_back("a discovery server cannot be used with DDS Security in Fast DDS 2.9 (its clients are never "
                         "authenticated through it): list the hosts as peers instead");
    if (!o.peers.empty()) problems.push_back("either peers or a discovery server, not both");
  }
  return problems;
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
  if (const std::vector<std::string> problems = check_discovery(o); !problems.empty()) throw DdsError(problems.front());
  auto& builtin = qos.wire_protocol().builtin;
  for (const std::string& a : o.peers) {
    // No port: Fast DDS announces to the well-known ports of the first 4 participants of
    // the domain on that host (the transport's default maxInitialPeersRange).
    eprosima::fastrtps::rtps::Locator_t peer;
    peer.kind = LOCATOR_KIND_UDPv4;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, a);
    builtin.initialPeersList.push_back(peer);
  }
  if (!o.discovery_server.empty()) {
    eprosima::fastdds::rtps::load_environment_server_info(o.discovery_server, builtin.discovery_config.m_DiscoveryServers);
    builtin.discovery_config.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
  }
  if (o.security.enabled) {
    const std::vector<std::string> problems = check_security(o.security);
    if (!problems.empty()) {
      std::string text = "DDS Security is on (identity '" + o.security.identity + "') but";
      for (std::size_t i = 0; i < problems.size(); ++i) text += (i ? "; " : " ") + problems[i];
      throw DdsError(text);
    }
    for (auto& [name, value] : security_properties(o.security)) qos.properties().properties().emplace_back(name, value);
  }
  on_peer_authentication_ = o.on_peer_authentication;
  on_peers_changed_ = o.on_peers_changed;
  std::string why;
  participant_ = with_errors_captured(
      [&] {
        return factory->create_participant(static_cast<fdds::DomainId_t>(o.domain_id), qos, this,
                                           fdds::StatusMask::none());
      },
      why);
  if (participant_ == nullptr) {
    std::string text = "cannot create a DDS participant on domain " + std::to_string(o.domain_id);
    if (o.security.enabled) text += " with DDS Security as '" + o.security.identity + "' from " + o.security.dir.string();
    throw DdsError(text + (why.empty() ? "" : ": " + why));
  }
  // Fast DDS says nothing when another program's socket keeps it from binding the
  // domain's discovery port: the process would run hearing nobody (ports.hpp).
  const bool client = builtin.discovery_config.discoveryProtocol == eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
  const int discovery_port = static_cast<int>(qos.wire_protocol().port.getMulticastPort(static_cast<std::uint32_t>(o.domain_id)));
  if (std::string held = client ? std::string() : udp_port_unshareable(discovery_port); !held.empty()) {
    factory->delete_participant(participant_);
    throw DdsError("cannot discover anyone on DDS domain " + std::to_string(o.domain_id) + " (discovery port " +
                   std::to_string(discovery_port) + "): " + held + "; stop that program, or use another domain");
  }
  secure_ = o.security.enabled;
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    factory->delete_participant(participant_);
    throw DdsError("cannot create a DDS publisher/subscriber");
  }
}

namespace {
std::string guid_prefix_text(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) {
  std::ostringstream out;
  out << prefix;
  return out.str();
}
}  // namespace

void Participant::on_participant_discovery(fdds::DomainParticipant*,
                                           eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) {
  using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
  const std::string key = guid_prefix_text(info.info.m_guid.guidPrefix);
  std::size_t n = 0;
  {
    std::lock_guard lock(peers_mutex_);
    if (info.status == Status::DISCOVERED_PARTICIPANT || info.status == Status::CHANGED_QOS_PARTICIPANT) {
      if (peer_names_.size() < 1024) peer_names_[key] = printable(info.info.m_participantName.to_string(), 64);
    } else {
      peer_names_.erase(key);
    }
    n = peer_names_.size();
  }
  if (on_peers_changed_) on_peers_changed_(n);
}

void Participant::onParticipantAuthentication(fdds::DomainParticipant*,
                                              eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) {
  const bool ok = info.status == eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT;
  if (!on_peer_authentication_) return;
  const std::string key = guid_prefix_text(info.guid.guidPrefix);
  std::string who;
  {
    std::lock_guard lock(peers_mutex_);
    auto it = peer_names_.find(key);
    who = it != peer_names_.end() && !it->second.empty() ? "'" + it->second + "' (" + key + ")" : key;
  }
  on_peer_authentication_(ok, who);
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
  std::string why;
  auto* w = with_errors_captured([&] { return p.publisher().create_datawriter_with_profile(&topic, std::string(info.qos)); },
                                 why);
  if (w == nullptr) {
    throw DdsError("cannot create a writer on " + std::string(info.name) + " with QoS profile '" +
                   std::string(info.qos) + "'" +
                   (p.secure() ? " (DDS Security: does this identity's permissions grant publishing it?)" : "") +
                   (why.empty() ? "" : ": " + why));
  }
  return w;
}

fdds::DataReader* make_reader(Participant& p, const topics::TopicInfo& info,
                              fdds::TopicDataType* type, fdds::DataReaderListener* l) {
  auto& topic = p.topic(info, type);
  std::string why;
  auto* r = with_errors_captured(
      [&] {
        return p.subscriber().create_datareader_with_profile(
            &topic, std::string(info.qos), l,
            fdds::StatusMask::data_available() << fdds::StatusMask::subscription_matched()
                                               << fdds::StatusMask::liveliness_changed());
      },
      why);
  if (r == nullptr) {
    throw DdsError("cannot create a reader on " + std::string(info.name) + " with QoS profile '" +
                   std::string(info.qos) + "'" +
                   (p.secure() ? " (DDS Security: does this identity's permissions grant subscribing to it?)" : "") +
                   (why.empty() ? "" : ": " + why));
  }
  return r;
}

}  // namespace detail
}  // namespace avf::dds
