// The experiment-logger's reader: like dds::Reader, with the history of the control
// topics deepened (their profile keeps one sample: the controller wants the newest, the
// logger wants them all), the publishing writer's identity for the row, and its writers
// matched and lost (the outages of publishers, docs/logger.md).
#pragma once

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <cstdint>
#include <functional>
#include <string>

#include "avf/core/periodic_loop.hpp"
#include "avf/dds/msg_rows.hpp"
#include "avf/dds/participant.hpp"

namespace avf::dds {

// FNV-1a over the writer's GUID, shifted to fit an SQLite INTEGER without a sign: the
// logger's `writer` column, which tells publishers (and restarts) apart.
inline std::uint64_t writer_id(const eprosima::fastdds::dds::SampleInfo& info) {
  std::uint64_t h = 1469598103934665603ull;
  for (std::size_t i = 0; i < 16; ++i) {
    h ^= info.publication_handle.value[i];
    h *= 1099511628211ull;
  }
  return h >> 1;
}

// The row of one sample for table `table` (of `columns` columns), received now.
template <class T>
logger::Row to_row(const T& sample, std::uint32_t table, std::size_t columns,
                   const eprosima::fastdds::dds::SampleInfo& info) {
  logger::Row row;
  row.table = table;
  row.recv_ns = wall_clock_ns();
  row.writer = writer_id(info);
  row.values.reserve(columns);
  fill_values(sample, row.values);
  return row;
}

template <class T>
class LogReader : private eprosima::fastdds::dds::DataReaderListener {
 public:
  using Callback = std::function<void(const T&, const eprosima::fastdds::dds::SampleInfo&)>;
  // What happened to the topic's writers, from the middleware's listener thread: one
  // matched or was lost (unmatched: deleted, or its participant's lease ran out), by
  // writer_id(); or one offers less than this reader asks (kIncompatible: Fast DDS names
  // the policy, not the writer, so `writer` is then the QoS policy id,
  // eprosima::fastdds::dds::QosPolicyId_t: 2 durability, 11 reliability).
  enum class WriterChange { kMatched, kLost, kIncompatible };
  using WriterCallback = std::function<void(std::uint64_t writer, WriterChange change)>;

  // min_depth: history depth of a control-profile reader (the others keep their profile).
  // durable: ask for the writers' history (TRANSIENT_LOCAL) where the topic's profile is
  // reliable and its writer profile offers it (configs/qos/avf_qos.xml: stream): a
  // restarted logger then receives what was published while it was down, up to the
  // writer's depth (docs/logger.md sizes it). A writer of another profiles file that
  // offers only VOLATILE is then incompatible (reported through on_writer).
  // Throws DdsError if the profile is missing or the reader cannot be created.
  LogReader(Participant& p, std::int32_t min_depth, Callback cb, WriterCallback on_writer = {}, bool durable = false)
      : participant_(p), cb_(std::move(cb)), on_writer_(std::move(on_writer)) {
    namespace fdds = eprosima::fastdds::dds;
    const auto& info = TopicOf<T>::info;
    auto& topic = p.topic(info, new typename TopicOf<T>::pubsub());
    fdds::DataReaderQos qos;
    if (p.subscriber().get_datareader_qos_from_profile(std::string(info.qos), qos) !=
        eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      throw DdsError("QoS profile '" + std::string(info.qos) + "' not found for " + std::string(info.name));
    }
    if ((info.qos == topics::kQosControl || info.qos == topics::kQosCommand) && qos.history().kind == fdds::KEEP_LAST_HISTORY_QOS &&
        qos.history().depth < min_depth) {
      qos.history().depth = min_depth;
      auto& rl = qos.resource_limits();
      if (rl.max_samples > 0 && rl.max_samples < min_depth) rl.max_samples = min_depth;
      if (rl.max_samples_per_instance > 0 && rl.max_samples_per_instance < min_depth) rl.max_samples_per_instance = min_depth;
      // Data sharing reads samples out of the writer's own history, which the control
      // profile keeps at one sample: a listener a few milliseconds late finds them
      // overwritten. Over the transport (UDP loopback with 4 MB socket buffers,
      // configs/qos/avf_qos.xml) every sample is delivered into this reader's deeper
      // history instead; the writer still never waits for it.
      qos.data_sharing().off();
    }
    // The logger records; it acts on no missing sample and no silent writer, so its
    // readers request no deadline and no liveliness lease (either would restart a timer
    // of the middleware's event thread on every sample; both match any writer's offer).
    qos.deadline().period = eprosima::fastrtps::c_TimeInfinite;
    qos.liveliness().lease_duration = eprosima::fastrtps::c_TimeInfinite;
    // Only where the profiles file makes the topic's writers offer it (a request above
    // the offer would match no writer at all).
    fdds::DataWriterQos offered;
    if (durable && qos.reliability().kind == fdds::RELIABLE_RELIABILITY_QOS &&
        p.publisher().get_datawriter_qos_from_profile(std::string(info.qos), offered) ==
            eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK &&
        offered.durability().kind >= fdds::TRANSIENT_LOCAL_DURABILITY_QOS) {
      qos.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    }
    reader_ = p.subscriber().create_datareader(&topic, qos, this,
                                               fdds::StatusMask::data_available() << fdds::StatusMask::subscription_matched()
                                                                                  << fdds::StatusMask::requested_incompatible_qos());
    if (reader_ == nullptr) throw DdsError("cannot create the logger's reader on " + std::string(info.name));
  }
  ~LogReader() override {
    reader_->set_listener(nullptr);
    participant_.subscriber().delete_datareader(reader_);
  }
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;

 private:
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) override {
    if (!on_writer_ || status.current_count_change == 0) return;
    // The same hash as a sample's writer column: SampleInfo's publication_handle and
    // this handle are both the writer's GUID.
    eprosima::fastdds::dds::SampleInfo info;
    info.publication_handle = status.last_publication_handle;
    on_writer_(writer_id(info), status.current_count_change > 0 ? WriterChange::kMatched : WriterChange::kLost);
  }

  void on_requested_incompatible_qos(eprosima::fastdds::dds::DataReader*,
                                     const eprosima::fastdds::dds::RequestedIncompatibleQosStatus& status) override {
    if (on_writer_ && status.total_count_change > 0) {
      on_writer_(static_cast<std::uint64_t>(status.last_policy_id), WriterChange::kIncompatible);
    }
  }

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
    eprosima::fastdds::dds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) cb_(sample_, info);
    }
  }

  Participant& participant_;
  Callback cb_;
  WriterCallback on_writer_;
  T sample_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace avf::dds
