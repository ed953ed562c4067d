// TensorBoard event files, written directly: a TFRecord stream (length, masked CRC-32C of the
// length, an Event protocol buffer, masked CRC-32C of it) whose events carry scalar summaries.
// TensorBoard reads every `events.out.tfevents.*` file in a run directory.
#pragma once
#include <cstdint>
#include <cstdio>
#include <string>

namespace edac::io {

// CRC-32C (Castagnoli), as TFRecord uses it.
std::uint32_t crc32c(const void* data, std::size_t size);

class EventWriter {
 public:
  // Opens `path` for appending; a new file starts with the file_version event. `truncate_to`
  // (when ≥ 0) first cuts an existing file back to that many bytes (a resumed run).
  explicit EventWriter(const std::string& path, long long truncate_to = -1);
  ~EventWriter();
  EventWriter(const EventWriter&) = delete;
  EventWriter& operator=(const EventWriter&) = delete;

  void scalar(const std::string& tag, long long step, double value, double wall_time);
  // Hands the events written so far to the OS (TensorBoard and the dashboard read them as they come).
  void flush();
  // Flushes and fsyncs; returns the file's size.
  long long sync();
  const std::string& path() const { return path_; }

 private:
  void record(const std::string& event);
  std::string path_;
  std::FILE* file_ = nullptr;
};

}  // namespace edac::io
