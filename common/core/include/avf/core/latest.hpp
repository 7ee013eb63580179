// Hand-off of the newest value between threads (STYLE: a DDS callback writes the newest
// value, the control thread takes it when it can and keeps the last one otherwise).
#pragma once

#include <cstdint>
#include <mutex>

namespace avf {

template <class T>
class Latest {
 public:
  // Producer side (a middleware callback): short critical section, no allocation for
  // fixed-size T.
  void put(const T& value) {
    std::lock_guard lock(mutex_);
    value_ = value;
    ++version_;
  }

  // Consumer side (the control thread): never blocks. Copies the value into `out` and
  // returns true if a newer one than `seen_version` is there and the lock was free.
  // false leaves `out` and `seen_version` as they were: the caller keeps its last value
  // (a put() in progress is taken on a later call). tests/core/test_latest.cpp.
  bool try_take(T& out, std::uint64_t& seen_version) {
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock() || version_ == seen_version) return false;
    out = value_;
    seen_version = version_;
    return true;
  }

  // Blocking copy for non-real-time readers.
  std::uint64_t get(T& out) {
    std::lock_guard lock(mutex_);
    out = value_;
    return version_;
  }

  std::uint64_t version() {
    std::lock_guard lock(mutex_);
    return version_;
  }

 private:
  std::mutex mutex_;
  T value_{};
  std::uint64_t version_ = 0;
};

}  // namespace avf
