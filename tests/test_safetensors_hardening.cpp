// The safetensors reader and writer against files no edac wrote: crafted headers with
// duplicate keys, lengths beyond the file, shapes whose product overflows, data offsets that
// overlap or leave gaps, and metadata that is not text.
#include <gtest/gtest.h>

#include "expect_text.h"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"
#include "core/text.h"
#include "io/safetensors.h"

namespace edac {
namespace {

namespace fs = std::filesystem;

fs::path scratch_file(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("edac_test_safetensors_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

// A file of the safetensors layout with any header text: 8-byte little-endian length (the
// header's own unless `length` is given), the header, then `data`.
std::string crafted_file(const std::string& name, const std::string& header, const std::string& data = "",
                         std::uint64_t length = UINT64_MAX) {
  if (length == UINT64_MAX) length = header.size();
  std::string bytes(8, '\0');
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<char>((length >> (8 * i)) & 0xff);
  bytes += header;
  bytes += data;
  const fs::path path = scratch_file(name);
  std::ofstream(path, std::ios::binary) << bytes;
  return path.string();
}

// The message read_safetensors throws for `path`, or "" when it reads it.
std::string read_error(const std::string& path) {
  try {
    io::read_safetensors(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::string floats(int n) { return std::string(static_cast<std::size_t>(n) * 4, '\0'); }


TEST(SafetensorsReader, ACraftedWellFormedFileReads) {
  const auto path = crafted_file("good.safetensors",
                                 R"({"__metadata__":{"k":"v"},"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
                                 R"("e":{"dtype":"F32","shape":[1000000000000,0],"data_offsets":[8,8]},)"
                                 R"("b":{"dtype":"F32","shape":[1,1],"data_offsets":[8,12]}}   )",
                                 floats(3));
  const io::TensorFile f = io::read_safetensors(path);
  EXPECT_EQ(f.metadata.at("k"), "v");
  EXPECT_EQ(f.tensors.at("a").values.size(), 2u);
  EXPECT_EQ(f.tensors.at("e").shape, (std::vector<std::int64_t>{1000000000000, 0}));  // no values
  EXPECT_TRUE(f.tensors.at("e").values.empty());
  EXPECT_EQ(f.tensors.at("b").values.size(), 1u);
}

TEST(SafetensorsReader, DuplicateKeysAnywhereInTheHeaderAreRefused) {
  const std::string tensor = R"({"dtype":"F32","shape":[1],"data_offsets":[0,4]})";
  const std::string twice = "{\"a\":" + tensor + ",\"a\":" + tensor + "}";
  EXPECT_CONTAINS(read_error(crafted_file("dup_tensor.safetensors", twice, floats(1))),
                  "duplicate key 'a' in the safetensors header");
  EXPECT_CONTAINS(read_error(crafted_file("dup_meta.safetensors",
                                          R"({"__metadata__":{"hidden":"32","hidden":"32,32"},"a":)" + tensor + "}",
                                          floats(1))),
                  "duplicate key 'hidden' in the safetensors header");
  EXPECT_CONTAINS(read_error(crafted_file("dup_field.safetensors",
                                          R"({"a":{"dtype":"F32","shape":[1],"shape":[2],"data_offsets":[0,4]}})",
                                          floats(1))),
                  "duplicate key 'shape' in the safetensors header");
  // The same key in two different objects is no duplicate.
  EXPECT_EQ(read_error(crafted_file("same_in_two.safetensors",
                                    R"({"__metadata__":{"a":"x"},"a":)" + tensor + "}", floats(1))),
            "");
}

TEST(SafetensorsReader, AFileThatIsNotSafetensorsIsNamedSo) {
  // A text file: its first 8 bytes read as an absurd header length.
  const fs::path text = scratch_file("README.md");
  std::ofstream(text) << "# edac\n\nA C++20 library and command line for offline reinforcement learning.\n";
  const std::string m = read_error(text.string());
  EXPECT_CONTAINS(m, text.string() + ": not a safetensors file (");
  EXPECT_EQ(m.find("truncated (header of"), std::string::npos) << m;
  // A length that fits but a header that is no JSON object.
  EXPECT_CONTAINS(read_error(crafted_file("array.safetensors", "[1, 2]  ")), "not a safetensors file (");
  EXPECT_CONTAINS(read_error(crafted_file("zero_length.safetensors", "", "abc")), "not a safetensors file (");
  EXPECT_CONTAINS(read_error(crafted_file("long_length.safetensors", "{}", "", 1000)), "not a safetensors file (");
  const fs::path short_file = scratch_file("short.safetensors");
  std::ofstream(short_file) << "{}";
  EXPECT_CONTAINS(read_error(short_file.string()), "not a safetensors file (shorter than its 8-byte header length)");
}

TEST(SafetensorsReader, AShapeWhoseProductOverflowsIsRefusedBeforeAllocating) {
  // 2^32 · 2^32 · 16 wraps to 0 in 64 bits; 2^62 · 4 to 0 as a byte count.
  for (const char* shape : {"[4294967296, 4294967296, 16]", "[4611686018427387904]", "[1000000000000]",
                            "[18446744073709551615]", "[3, 6148914691236517206]"}) {
    const std::string m = read_error(crafted_file(
        "big_shape.safetensors", std::string(R"({"a":{"dtype":"F32","shape":)") + shape + R"(,"data_offsets":[0,0]}})"));
    EXPECT_CONTAINS(m, "tensor 'a'");
    EXPECT_EQ(m.find("_M_default_append"), std::string::npos) << m;
  }
  EXPECT_CONTAINS(read_error(crafted_file("negative_dim.safetensors",
                                          R"({"a":{"dtype":"F32","shape":[-1,-4],"data_offsets":[0,16]}})", floats(4))),
                  "not a non-negative integer");
  EXPECT_CONTAINS(read_error(crafted_file("float_dim.safetensors",
                                          R"({"a":{"dtype":"F32","shape":[4.0],"data_offsets":[0,16]}})", floats(4))),
                  "not a non-negative integer");
}

TEST(SafetensorsReader, DataOffsetsMustTileTheDataSection) {
  const std::string a = R"("a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]})";
  EXPECT_CONTAINS(read_error(crafted_file("larger.safetensors", "{" + a + "}", floats(1))),
                  "has shape [2]: more values than the file's data section (4 bytes) holds");
  EXPECT_CONTAINS(read_error(crafted_file("outside.safetensors",
                                          R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[8,12]}})", floats(2))),
                  "data_offsets [8, 12] lie outside the data section of 8 bytes");
  EXPECT_CONTAINS(read_error(crafted_file("backwards.safetensors",
                                          R"({"a":{"dtype":"F32","shape":[0],"data_offsets":[4,0]}})", floats(1))),
                  "outside the data section");
  EXPECT_CONTAINS(read_error(crafted_file("mismatch.safetensors",
                                          R"({"a":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})", floats(4))),
                  "hold 8 bytes, its shape (3) needs 12");
  EXPECT_CONTAINS(read_error(crafted_file("overlap.safetensors",
                                          "{" + a + R"(,"b":{"dtype":"F32","shape":[2],"data_offsets":[4,12]}})",
                                          floats(3))),
                  "tensors 'a' and 'b' overlap");
  EXPECT_CONTAINS(read_error(crafted_file("alias.safetensors",
                                          "{" + a + R"(,"b":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})",
                                          floats(2))),
                  "overlap");
  EXPECT_CONTAINS(read_error(crafted_file("gap.safetensors",
                                          "{" + a + R"(,"b":{"dtype":"F32","shape":[1],"data_offsets":[12,16]}})",
                                          floats(4))),
                  "bytes [8, 12) of the data section belong to no tensor");
  EXPECT_CONTAINS(read_error(crafted_file("trailing.safetensors", "{" + a + "}", floats(3))),
                  "4 bytes after the last tensor");
  EXPECT_CONTAINS(read_error(crafted_file("three_offsets.safetensors",
                                          R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8,8]}})", floats(2))),
                  "not [begin, end]");
}

TEST(SafetensorsReader, DtypeMetadataAndEntriesAreChecked) {
  EXPECT_CONTAINS(read_error(crafted_file("f16.safetensors", R"({"a":{"dtype":"F16","shape":[2],"data_offsets":[0,4]}})",
                                          floats(1))),
                  "has dtype F16, expected F32");
  EXPECT_CONTAINS(read_error(crafted_file("meta_number.safetensors",
                                          R"({"__metadata__":{"steps":1000},"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})",
                                          floats(1))),
                  "metadata 'steps' is a JSON number, not a string");
  EXPECT_CONTAINS(read_error(crafted_file("meta_array.safetensors", R"({"__metadata__":["x"]})")),
                  "__metadata__ in the safetensors header is a JSON array");
  EXPECT_CONTAINS(read_error(crafted_file("entry_string.safetensors", R"({"a":"F32"})")), "not an object");
  EXPECT_CONTAINS(read_error(crafted_file("no_shape.safetensors", R"({"a":{"dtype":"F32","data_offsets":[0,0]}})")),
                  "has no \"shape\"");
  EXPECT_CONTAINS(read_error(crafted_file("nul.safetensors", std::string("{}\0{\"a\":1}", 10))), "NUL byte");
  EXPECT_CONTAINS(read_error(crafted_file("deep.safetensors", "{\"a\":" + std::string(100, '[') + std::string(100, ']') + "}")),
                  "nested deeper");
  // The JSON parser's message quotes the bad byte; the message escapes it.
  const std::string bad_utf8 = read_error(crafted_file("bad_utf8.safetensors", "{\"\xff\":1}"));
  EXPECT_CONTAINS(bad_utf8, "malformed safetensors header");
  EXPECT_EQ(first_invalid_utf8(bad_utf8), std::string::npos) << bad_utf8;
}

TEST(SafetensorsWriter, MetadataThatIsNotUtf8IsAClearErrorNamingTheKey) {
  const std::string path = scratch_file("writer.safetensors").string();
  io::TensorFile f;
  f.tensors["a"] = {{1}, {1.0f}};
  f.metadata["dataset"] = "/data/caf\xe9.hdf5";  // Latin-1, not UTF-8
  try {
    io::write_safetensors(path, f);
    FAIL();
  } catch (const Error& e) {
    EXPECT_CONTAINS(e.what(), "metadata 'dataset' value is not valid UTF-8 (byte 0xe9 at offset 9)");
    EXPECT_EQ(std::string(e.what()).find("type_error"), std::string::npos) << e.what();
  }
  f.metadata.clear();
  f.metadata["k\xc3"] = "v";
  EXPECT_THROW(io::write_safetensors(path, f), Error);
  f.metadata.clear();
  f.tensors["\xfe"] = {{1}, {1.0f}};
  EXPECT_THROW(io::write_safetensors(path, f), Error);
  // Any valid UTF-8 round-trips.
  f.tensors.erase("\xfe");
  f.metadata["note"] = "caf\xc3\xa9 \xf0\x9f\x99\x82 \x01";
  io::write_safetensors(path, f);
  EXPECT_EQ(io::read_safetensors(path).metadata.at("note"), f.metadata["note"]);
}

TEST(Utf8, InvalidBytesAreFoundAndEscaped) {
  EXPECT_EQ(first_invalid_utf8("plain ascii"), std::string::npos);
  EXPECT_EQ(first_invalid_utf8("\xc3\xa9\xe2\x82\xac\xf0\x9f\x99\x82"), std::string::npos);
  EXPECT_EQ(first_invalid_utf8("ab\xff"), 2u);
  EXPECT_EQ(first_invalid_utf8("\xc0\x80"), 0u);          // overlong NUL
  EXPECT_EQ(first_invalid_utf8("\xed\xa0\x80"), 0u);      // a surrogate
  EXPECT_EQ(first_invalid_utf8("\xf4\x90\x80\x80"), 0u);  // beyond U+10FFFF
  EXPECT_EQ(first_invalid_utf8("x\xe2\x82"), 1u);         // cut short
  EXPECT_EQ(escape_invalid_utf8("a\xff" "b\xc3\xa9"), "a\\xffb\xc3\xa9");
}

}  // namespace
}  // namespace edac
