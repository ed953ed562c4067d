#include "io/safetensors.h"

#include <fcntl.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"

namespace edac::io {

const Tensor& TensorFile::at(const std::string& name, const std::string& path) const {
  auto it = tensors.find(name);
  if (it == tensors.end()) throw Error(path + ": tensor '" + name + "' is missing");
  return it->second;
}

void write_file_atomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw Error(path + ": cannot create " + tmp + ": " + std::strerror(errno));
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n <= 0) {
      ::close(fd);
      std::filesystem::remove(tmp);
      throw Error(path + ": write failed: " + std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    std::filesystem::remove(tmp);
    throw Error(path + ": cannot flush to disk");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw Error(path + ": cannot move the finished file into place: " + ec.message());
  }
}

void remove_temporary_files(const std::string& folder) {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(folder, ec))
    if (entry.path().filename().string().find(".tmp-") != std::string::npos) std::filesystem::remove(entry.path(), ec);
}

void write_safetensors(const std::string& path, const TensorFile& file) {
  nlohmann::json header = nlohmann::json::object();
  if (!file.metadata.empty()) header["__metadata__"] = file.metadata;
  std::size_t offset = 0;
  for (const auto& [name, t] : file.tensors) {
    std::int64_t n = 1;
    for (auto d : t.shape) n *= d;
    require(n == static_cast<std::int64_t>(t.values.size()), path + ": tensor '" + name + "' shape does not match its data");
    const std::size_t bytes = t.values.size() * sizeof(float);
    header[name] = {{"dtype", "F32"}, {"shape", t.shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string text = header.dump();
  while ((text.size() + 8) % 8 != 0) text.push_back(' ');  // data 8-byte aligned, as the reference writer pads
  std::string out(8, '\0');
  const std::uint64_t length = text.size();
  for (int i = 0; i < 8; ++i) out[i] = static_cast<char>((length >> (8 * i)) & 0xff);
  out += text;
  for (const auto& [name, t] : file.tensors)
    out.append(reinterpret_cast<const char*>(t.values.data()), t.values.size() * sizeof(float));
  write_file_atomically(path, out);
}

TensorFile read_safetensors(const std::string& path) {
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(path, ec);
  if (ec) throw Error(path + ": cannot open: " + ec.message());
  std::string bytes(file_size, '\0');
  std::ifstream in(path, std::ios::binary);
  if (!in || !in.read(bytes.data(), static_cast<std::streamsize>(file_size))) throw Error(path + ": cannot read");
  if (bytes.size() < 8) throw Error(path + ": not a safetensors file (shorter than its 8-byte header length)");
  std::uint64_t length = 0;
  for (int i = 0; i < 8; ++i) length |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[i])) << (8 * i);
  if (length > bytes.size() - 8) throw Error(path + ": truncated (header of " + std::to_string(length) + " bytes)");
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(bytes.substr(8, length));
  } catch (const std::exception& e) {
    throw Error(path + ": malformed safetensors header: " + untagged_message(e));
  }
  if (!header.is_object()) throw Error(path + ": malformed safetensors header (not an object)");
  const std::size_t data_start = 8 + length, data_size = bytes.size() - data_start;
  TensorFile file;
  for (const auto& [name, entry] : header.items()) {
    if (name == "__metadata__") {
      for (const auto& [k, v] : entry.items())
        if (v.is_string()) file.metadata[k] = v.get<std::string>();
      continue;
    }
    try {
      if (entry.at("dtype").get<std::string>() != "F32")
        throw Error(path + ": tensor '" + name + "' has dtype " + entry.at("dtype").get<std::string>() + ", expected F32");
      Tensor t;
      t.shape = entry.at("shape").get<std::vector<std::int64_t>>();
      const auto offsets = entry.at("data_offsets").get<std::vector<std::uint64_t>>();
      std::int64_t n = 1;
      for (auto d : t.shape) {
        if (d < 0) throw Error(path + ": tensor '" + name + "' has a negative dimension");
        n *= d;
      }
      if (offsets.size() != 2 || offsets[1] < offsets[0] || offsets[1] > data_size ||
          offsets[1] - offsets[0] != static_cast<std::uint64_t>(n) * sizeof(float))
        throw Error(path + ": tensor '" + name + "' lies outside the file or does not match its shape (truncated?)");
      t.values.resize(n);
      std::memcpy(t.values.data(), bytes.data() + data_start + offsets[0], n * sizeof(float));
      file.tensors[name] = std::move(t);
    } catch (const nlohmann::json::exception& e) {
      throw Error(path + ": tensor '" + name + "': malformed entry: " + e.what());
    }
  }
  return file;
}

}  // namespace edac::io
