#include "io/tensorboard.h"

#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "core/error.h"

namespace edac::io {
namespace {

std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0x82F63B78u ^ (c >> 1) : c >> 1;  // reflected Castagnoli
    table[i] = c;
  }
  return table;
}

std::uint32_t masked_crc(const void* data, std::size_t size) {
  const std::uint32_t crc = crc32c(data, size);
  return ((crc >> 15) | (crc << 17)) + 0xa282ead8u;
}

// Protocol-buffer encoding, the few pieces an Event needs.
void varint(std::string& out, std::uint64_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<char>(v));
}
void tag(std::string& out, int field, int wire_type) { varint(out, static_cast<std::uint64_t>(field) << 3 | wire_type); }
template <class T>
void fixed(std::string& out, T v) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &v, sizeof(T));  // little-endian on every machine we build for
  out.append(bytes, sizeof(T));
}
void bytes_field(std::string& out, int field, const std::string& value) {
  tag(out, field, 2);
  varint(out, value.size());
  out += value;
}

// Event { double wall_time = 1; int64 step = 2; string file_version = 3; Summary summary = 5; }
std::string event_header(double wall_time, long long step) {
  std::string e;
  tag(e, 1, 1);
  fixed(e, wall_time);
  tag(e, 2, 0);
  varint(e, static_cast<std::uint64_t>(step));
  return e;
}

}  // namespace

std::uint32_t crc32c(const void* data, std::size_t size) {
  static const std::array<std::uint32_t, 256> table = make_crc_table();
  const auto* p = static_cast<const unsigned char*>(data);
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) c = table[(c ^ p[i]) & 0xff] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

EventWriter::EventWriter(const std::string& path, long long truncate_to) : path_(path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const bool existed = fs::exists(path, ec);
  if (existed && truncate_to >= 0) {
    fs::resize_file(path, static_cast<std::uintmax_t>(truncate_to), ec);
    if (ec) throw Error("cannot truncate TensorBoard file '" + path + "': " + ec.message());
  }
  file_ = std::fopen(path.c_str(), "ab");
  if (!file_) throw Error("cannot open TensorBoard file '" + path + "': " + std::strerror(errno));
  if (!existed || truncate_to == 0) {
    std::string e = event_header(0.0, 0);
    bytes_field(e, 3, "brain.Event:2");
    record(e);
  }
}

EventWriter::~EventWriter() {
  if (file_) std::fclose(file_);
}

void EventWriter::record(const std::string& event) {
  std::string r;
  const std::uint64_t length = event.size();
  fixed(r, length);
  fixed(r, masked_crc(r.data(), 8));
  r += event;
  fixed(r, masked_crc(event.data(), event.size()));
  if (std::fwrite(r.data(), 1, r.size(), file_) != r.size())
    throw Error("cannot write TensorBoard file '" + path_ + "': " + std::strerror(errno));
}

void EventWriter::scalar(const std::string& name, long long step, double value, double wall_time) {
  // Summary { repeated Value value = 1; }  Value { string tag = 1; float simple_value = 2; }
  std::string v;
  bytes_field(v, 1, name);
  tag(v, 2, 5);
  fixed(v, static_cast<float>(value));
  std::string summary;
  bytes_field(summary, 1, v);
  std::string e = event_header(wall_time, step);
  bytes_field(e, 5, summary);
  record(e);
}

void EventWriter::flush() {
  if (std::fflush(file_) != 0) throw Error("cannot write TensorBoard file '" + path_ + "': " + std::strerror(errno));
}

long long EventWriter::sync() {
  if (std::fflush(file_) != 0 || ::fsync(fileno(file_)) != 0)
    throw Error("cannot write TensorBoard file '" + path_ + "': " + std::strerror(errno));
  return static_cast<long long>(std::ftell(file_));
}

}  // namespace edac::io
