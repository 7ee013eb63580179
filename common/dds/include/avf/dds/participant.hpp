// DDS participant, typed writers and readers.
//
// QoS comes from the XML profiles file by profile name (configs/qos/avf_qos.xml);
// entities are created once at configure time and deleted by destructors; a failure
// to create one throws DdsError (STYLE: constructors fail loudly).
#pragma once

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "avf/dds/security.hpp"
#include "avf/dds/types.hpp"

namespace avf::dds {

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ParticipantOptions {
  int domain_id = 0;
  std::string name;                           // participant name: the service name
  std::filesystem::path profiles_file;        // empty: FASTDDS_DEFAULT_PROFILES_FILE / built-in
  std::string participant_profile = "avf_participant";
  // Discovery where multicast does not reach (docs/running.md, "Several hosts"): the
  // IPv4 addresses of the other hosts, announced to by unicast (works with security), or
  // the discovery servers ("IP:PORT;IP:PORT", the i-th run as `fastdds discovery -i i`;
  // Fast DDS 2.9 cannot authenticate through one, so not with security).
  std::vector<std::string> peers;
  std::string discovery_server;
  SecurityOptions security;                   // off: a plain participant
  // With security: called (from a middleware thread) when a remote participant was
  // authenticated or refused, with its name where discovery told it, else its GUID.
  std::function<void(bool authorized, const std::string& who)> on_peer_authentication;
  // Called (from a middleware thread) with the number of remote participants discovered
  // now (with security: authenticated), whenever it changes.
  std::function<void(std::size_t)> on_peers_changed;
};

class Participant : private eprosima::fastdds::dds::DomainParticipantListener {
 public:
  explicit Participant(const ParticipantOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant& raw() { return *participant_; }
  int domain_id() const { return domain_id_; }
  // Whether DDS Security is on for this participant (authentication, access control).
  bool secure() const { return secure_; }

  // The topic `info`, created on first use with `type` registered under info.type.
  eprosima::fastdds::dds::Topic& topic(const topics::TopicInfo& info,
                                       eprosima::fastdds::dds::TopicDataType* type);
  eprosima::fastdds::dds::Publisher& publisher() { return *publisher_; }
  eprosima::fastdds::dds::Subscriber& subscriber() { return *subscriber_; }

 private:
  std::mutex mutex_;
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  void onParticipantAuthentication(eprosima::fastdds::dds::DomainParticipant*,
                                   eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override;

  int domain_id_;
  bool secure_ = false;
  std::function<void(bool, const std::string&)> on_peer_authentication_;
  std::function<void(std::size_t)> on_peers_changed_;
  std::mutex peers_mutex_;
  std::map<std::string, std::string> peer_names_;  // GUID prefix -> participant name (discovered)
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*, std::less<>> topics_;
};

// The peers of a comma-separated list ("169.254.77.1, 169.254.77.2"), each trimmed of
// spaces; an empty item stays (check_discovery names it); "" gives none.
std::vector<std::string> parse_peers(const std::string& list);

// What is wrong with the discovery options (peers, discovery_server, and their
// combination with security), one entry each; empty: usable.
std::vector<std::string> check_discovery(const ParticipantOptions& options);

// Loads the XML profiles once per process (before any default QoS is read): `file`, else
// FASTDDS_DEFAULT_PROFILES_FILE. Throws DdsError naming the file and what is wrong.
void load_profiles(const std::filesystem::path& file);

// What the start checks before it creates a participant (and `--check-config` with it):
// loads the profiles as load_profiles does and looks for `participant_profile` and, for
// every QoS class of topics::kAll, a data_writer and a data_reader profile. Each problem
// names the file (or the variable that named it) and the element; empty: all there.
struct ProfileProblem {
  bool participant_profile = false;  // about that name (else about the file)
  std::string text;
};
std::vector<ProfileProblem> check_profiles(const std::filesystem::path& file, const std::string& participant_profile);

namespace detail {
eprosima::fastdds::dds::DataWriter* make_writer(Participant& p, const topics::TopicInfo& info,
                                                eprosima::fastdds::dds::TopicDataType* type);
eprosima::fastdds::dds::DataReader* make_reader(Participant& p, const topics::TopicInfo& info,
                                                eprosima::fastdds::dds::TopicDataType* type,
                                                eprosima::fastdds::dds::DataReaderListener* l);
}  // namespace detail

// A typed writer on the topic bound to T (types.hpp), with the topic's QoS profile.
template <class T>
class Writer {
 public:
  explicit Writer(Participant& p)
      : participant_(p),
        writer_(detail::make_writer(p, TopicOf<T>::info, new typename TopicOf<T>::pubsub())) {}
  ~Writer() { participant_.publisher().delete_datawriter(writer_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Never allocates for bounded types; returns false if the middleware refused.
  bool write(const T& sample) { return writer_->write(const_cast<T*>(&sample)); }
  std::size_t matched_readers() const {
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return static_cast<std::size_t>(status.current_count);
  }
  eprosima::fastdds::dds::DataWriter& raw() { return *writer_; }

 private:
  Participant& participant_;
  eprosima::fastdds::dds::DataWriter* writer_;
};

// A typed reader: `on_sample` runs in the middleware's listener thread for every valid
// sample, with a reference to a sample buffer owned by the reader (copy what you keep).
// `on_batch_end`, if given, runs in the same thread once the samples that had arrived
// are taken (after at least one valid sample): a reader that acts only on the newest
// sample keeps it in on_sample and acts here.
template <class T>
class Reader : private eprosima::fastdds::dds::DataReaderListener {
 public:
  using Callback = std::function<void(const T&, const eprosima::fastdds::dds::SampleInfo&)>;
  using BatchEnd = std::function<void()>;

  Reader(Participant& p, Callback on_sample, BatchEnd on_batch_end = {})
      : participant_(p), on_sample_(std::move(on_sample)), on_batch_end_(std::move(on_batch_end)) {
    reader_ = detail::make_reader(p, TopicOf<T>::info, new typename TopicOf<T>::pubsub(), this);
  }
  ~Reader() {
    reader_->set_listener(nullptr);
    participant_.subscriber().delete_datareader(reader_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  std::uint64_t received() const { return received_.load(std::memory_order_relaxed); }
  // Writers currently matched (kept by the listener: lock-free to read from any thread).
  std::size_t matched_writers() const { return matched_.load(std::memory_order_acquire); }
  // Matched writers whose liveliness holds (the writer's liveliness lease, QoS; a writer
  // without a lease is alive while matched). A stopped or killed writer process drops out
  // here after its lease, long before the participant lease unmatches it.
  std::size_t alive_writers() const { return alive_.load(std::memory_order_acquire); }
  eprosima::fastdds::dds::DataReader& raw() { return *reader_; }

 private:
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) override {
    matched_.store(static_cast<std::size_t>(status.current_count), std::memory_order_release);
  }

  void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                             const eprosima::fastdds::dds::LivelinessChangedStatus& status) override {
    alive_.store(static_cast<std::size_t>(std::max(0, status.alive_count)), std::memory_order_release);
  }

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
    eprosima::fastdds::dds::SampleInfo info;
    bool any = false;
    while (reader->take_next_sample(&sample_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      received_.fetch_add(1, std::memory_order_relaxed);
      any = true;
      on_sample_(sample_, info);
    }
    if (any && on_batch_end_) on_batch_end_();
  }

  Participant& participant_;
  Callback on_sample_;
  BatchEnd on_batch_end_;
  T sample_;  // constructed once: a generated type's constructor is not free
  std::atomic<std::uint64_t> received_{0};
  std::atomic<std::size_t> matched_{0};
  std::atomic<std::size_t> alive_{0};
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace avf::dds
