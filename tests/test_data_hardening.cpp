// Dataset files that are hostile or damaged: link cycles, external links, declared sizes the
// file does not hold, float64 values float32 cannot hold, write failures, malformed Minari
// episodes, and a seeded mutation run over truncated and bit-flipped files. Every case ends in
// a result or an edac::Error naming the file, never a crash or another exception type.
#include <gtest/gtest.h>

#include "expect_text.h"
#include <hdf5.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "core/error.h"
#include "helpers.h"
#include "core/rng.h"
#include "data/d4rl.h"
#include "data/dataset.h"
#include "data/minari.h"
#include "data/transitions.h"

namespace edac {
namespace {

namespace fs = std::filesystem;

// A fresh directory for one test, removed when the test ends.
struct TestDir {
  fs::path path;
  explicit TestDir(const std::string& name) {
    std::string leaf = "edac_test_data_hardening_";
    leaf += std::to_string(::getpid());
    leaf += "_";
    leaf += name;
    path = fs::temp_directory_path() / leaf;
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TestDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
  TestDir(const TestDir&) = delete;
  TestDir& operator=(const TestDir&) = delete;
  fs::path operator/(const std::string& name) const { return path / name; }
};

using testing::error_of;


// A file written with the raw HDF5 API (contiguous datasets, as h5py writes without options).
struct RawFile {
  hid_t file;
  explicit RawFile(const std::string& path) { file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT); }
  ~RawFile() { H5Fclose(file); }
  RawFile(const RawFile&) = delete;
  RawFile& operator=(const RawFile&) = delete;

  // Writes `data` (may be null: the dataset is declared but never written) with `dcpl`.
  void write(const std::string& key, hid_t type, const void* data, std::vector<hsize_t> dims,
             hid_t dcpl = H5P_DEFAULT) {
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t space = dims.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(int(dims.size()), dims.data(), nullptr);
    // No modification times in object headers: the same calls give the same bytes, so a
    // mutation seed always makes the same cases.
    hid_t own_dcpl = dcpl == H5P_DEFAULT ? H5Pcreate(H5P_DATASET_CREATE) : H5Pcopy(dcpl);
    H5Pset_obj_track_times(own_dcpl, 0);
    hid_t d = H5Dcreate2(file, key.c_str(), type, space, lcpl, own_dcpl, H5P_DEFAULT);
    H5Pclose(own_dcpl);
    EXPECT_GE(d, 0) << key;
    if (data) {
      EXPECT_GE(H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), 0) << key;
    }
    H5Dclose(d);
    H5Sclose(space);
    H5Pclose(lcpl);
  }
  void group(const std::string& key) {
    hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
    H5Pset_obj_track_times(gcpl, 0);
    hid_t g = H5Gcreate2(file, key.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT);
    H5Pclose(gcpl);
    EXPECT_GE(g, 0) << key;
    H5Gclose(g);
  }
  void text(const std::string& key, const std::string& value) {
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, value.size());
    write(key, type, value.data(), {});
    H5Tclose(type);
  }
};

// A valid hopper-shaped D4RL file of `rows` rows (obs 11, act 3, infos and metadata groups).
void write_valid_d4rl(RawFile& f, hsize_t rows, hid_t obs_type = H5T_NATIVE_FLOAT) {
  std::vector<double> obs(rows * 11), act(rows * 3, 0.25), rew(rows, 1.0), q(rows * 6, 0.0);
  for (std::size_t i = 0; i < obs.size(); ++i) obs[i] = 0.01 * double(i % 97);
  std::vector<std::uint8_t> terminals(rows, 0), timeouts(rows, 0);
  terminals[rows / 2] = 1;
  timeouts[rows - 2] = 1;
  // Data in memory as double; the file's type is what the datasets are created with.
  auto write_as = [&](const std::string& key, hid_t file_type, const std::vector<double>& v, std::vector<hsize_t> dims) {
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t space = H5Screate_simple(int(dims.size()), dims.data(), nullptr);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_obj_track_times(dcpl, 0);
    hid_t d = H5Dcreate2(f.file, key.c_str(), file_type, space, lcpl, dcpl, H5P_DEFAULT);
    H5Pclose(dcpl);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    H5Dclose(d);
    H5Sclose(space);
    H5Pclose(lcpl);
  };
  write_as("observations", obs_type, obs, {rows, 11});
  write_as("actions", H5T_NATIVE_FLOAT, act, {rows, 3});
  write_as("rewards", H5T_NATIVE_FLOAT, rew, {rows});
  f.write("terminals", H5T_NATIVE_UINT8, terminals.data(), {rows});
  f.write("timeouts", H5T_NATIVE_UINT8, timeouts.data(), {rows});
  write_as("infos/qpos", H5T_NATIVE_DOUBLE, q, {rows, 6});
  write_as("infos/qvel", H5T_NATIVE_DOUBLE, q, {rows, 6});
  f.text("metadata/env", "hopper");
  f.text("metadata/algorithm", "SAC");
}

std::string valid_d4rl_file(const TestDir& dir, const std::string& name, hsize_t rows = 20) {
  const std::string path = (dir / name).string();
  RawFile f(path);
  write_valid_d4rl(f, rows);
  return path;
}

// What `edac dataset info` and `edac train` do with a file: read, validate, build the
// transition set and the episode statistics.
void read_validate_and_summarise(const std::string& path) {
  const data::D4rlDataset dataset = data::read_dataset(path);
  data::validate(dataset);
  const data::TransitionSet transitions = data::training_transitions(dataset);
  const auto episodes = data::split_episodes(dataset);
  (void)data::return_stats(episodes);
  (void)transitions;
}

int count_keys_with_prefix(const data::D4rlDataset& d, const std::string& prefix) {
  int n = 0;
  for (const auto& a : d.arrays) n += a.key.rfind(prefix, 0) == 0;
  return n;
}

// ---------------------------------------------------------------------------------------------
// Link cycles and external links

TEST(DataHardening, HardLinkCyclesAreWalkedOnceLikeH5pyVisititems) {
  const TestDir dir("cycles");
  const std::string path = (dir / "hopper_medium-v2.hdf5").string();
  {
    RawFile f(path);
    write_valid_d4rl(f, 20);
    // infos/self → infos (h5py: g['self'] = g), infos/root → /, and a soft link back to infos.
    ASSERT_GE(H5Lcreate_hard(f.file, "infos", f.file, "infos/self", H5P_DEFAULT, H5P_DEFAULT), 0);
    ASSERT_GE(H5Lcreate_hard(f.file, "/", f.file, "infos/root", H5P_DEFAULT, H5P_DEFAULT), 0);
    ASSERT_GE(H5Lcreate_soft("/infos", f.file, "metadata/loop", H5P_DEFAULT, H5P_DEFAULT), 0);
  }
  data::D4rlDataset d;
  ASSERT_EQ(error_of([&] { d = data::read_dataset(path); }), "");
  EXPECT_EQ(d.rows, 20);
  // Each object once, under the first name the walk reaches it by.
  EXPECT_EQ(count_keys_with_prefix(d, "infos/qpos"), 1);
  EXPECT_EQ(count_keys_with_prefix(d, "infos/self"), 0);
  EXPECT_EQ(count_keys_with_prefix(d, "infos/root"), 0);
  EXPECT_EQ(count_keys_with_prefix(d, "metadata/loop"), 0);
  EXPECT_EQ(d.metadata.at("algorithm"), "SAC");
  EXPECT_EQ(error_of([&] { read_validate_and_summarise(path); }), "");
}

TEST(DataHardening, AFifoOrDeviceIsRefusedWithoutWaitingForAWriter) {
  const TestDir dir("fifo");
  const std::string fifo = (dir / "hopper-medium-v2.hdf5").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // Opening a FIFO with no writer blocks forever: the check must come before any open.
  EXPECT_CONTAINS(error_of([&] { data::read_dataset(fifo); }), fifo + ": not a regular file");
  EXPECT_CONTAINS(error_of([&] { data::read_dataset("/dev/null"); }), "/dev/null: not a regular file");
}

TEST(DataHardening, GroupsNestedTooDeepAreAnErrorNotAStackOverflow) {
  const TestDir dir("deep");
  const std::string path = (dir / "deep.hdf5").string();
  {
    RawFile f(path);
    write_valid_d4rl(f, 20);
    std::string key = "infos/deep";
    for (int level = 0; level < 80; ++level) {
      f.group(key);
      key += "/g";
    }
  }
  const std::string message = error_of([&] { (void)data::read_dataset(path); });
  EXPECT_CONTAINS(message, path);
  EXPECT_CONTAINS(message, "nested more than 64 groups deep");
}

TEST(DataHardening, ExternalLinksAndExternalStorageAreNotFollowedOutOfTheFile) {
  const TestDir dir("external");
  // A valid file the links point into: without the check, its data would be read.
  const std::string target = valid_d4rl_file(dir, "target.hdf5");
  const std::string required = (dir / "required.hdf5").string();
  {
    RawFile f(required);
    write_valid_d4rl(f, 20);
    H5Ldelete(f.file, "observations", H5P_DEFAULT);
    ASSERT_GE(H5Lcreate_external(target.c_str(), "/observations", f.file, "observations", H5P_DEFAULT, H5P_DEFAULT), 0);
  }
  std::string message = error_of([&] { (void)data::read_dataset(required); });
  EXPECT_CONTAINS(message, required);
  EXPECT_CONTAINS(message, "observations: is an external link to " + target + ":/observations");

  // An optional key through an external link is refused too (it would change the data).
  const std::string optional_key = (dir / "optional.hdf5").string();
  {
    RawFile f(optional_key);
    write_valid_d4rl(f, 20);
    H5Ldelete(f.file, "timeouts", H5P_DEFAULT);
    ASSERT_GE(H5Lcreate_external(target.c_str(), "/timeouts", f.file, "timeouts", H5P_DEFAULT, H5P_DEFAULT), 0);
  }
  message = error_of([&] { (void)data::read_dataset(optional_key); });
  EXPECT_CONTAINS(message, "timeouts: is an external link");

  // An external link elsewhere is neither followed nor listed.
  const std::string unused = (dir / "unused.hdf5").string();
  {
    RawFile f(unused);
    write_valid_d4rl(f, 20);
    ASSERT_GE(H5Lcreate_external(target.c_str(), "/", f.file, "infos/elsewhere", H5P_DEFAULT, H5P_DEFAULT), 0);
    ASSERT_GE(H5Lcreate_external("/no/such/file.hdf5", "/", f.file, "infos/missing", H5P_DEFAULT, H5P_DEFAULT), 0);
  }
  data::D4rlDataset d;
  ASSERT_EQ(error_of([&] { d = data::read_dataset(unused); }), "");
  EXPECT_EQ(count_keys_with_prefix(d, "infos/elsewhere"), 0);
  EXPECT_EQ(count_keys_with_prefix(d, "infos/missing"), 0);

  // Raw data in an external file (H5Pset_external) would read any file on disk.
  const std::string raw_external = (dir / "raw_external.hdf5").string();
  {
    std::ofstream((dir / "raw.bin").string(), std::ios::binary) << std::string(20 * 3 * 4, '\0');
    RawFile f(raw_external);
    write_valid_d4rl(f, 20);
    H5Ldelete(f.file, "actions", H5P_DEFAULT);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_external(dcpl, (dir / "raw.bin").string().c_str(), 0, 20 * 3 * 4);
    f.write("actions", H5T_NATIVE_FLOAT, nullptr, {20, 3}, dcpl);
    H5Pclose(dcpl);
  }
  message = error_of([&] { (void)data::read_dataset(raw_external); });
  EXPECT_CONTAINS(message, raw_external);
  EXPECT_CONTAINS(message, "actions: stores its data in an external file");
}

// ---------------------------------------------------------------------------------------------
// Declared sizes against what the file holds

TEST(DataHardening, DeclaredShapesTheFileDoesNotHoldAreRefusedBeforeAllocating) {
  const TestDir dir("sizes");
  // Declared (10^8, 11) float32 but never written: 4.4 GB claimed by a file of a few KB.
  const std::string unwritten = (dir / "unwritten.hdf5").string();
  {
    RawFile f(unwritten);
    write_valid_d4rl(f, 20);
    H5Ldelete(f.file, "observations", H5P_DEFAULT);
    f.write("observations", H5T_NATIVE_FLOAT, nullptr, {100000000, 11});
  }
  EXPECT_LT(fs::file_size(unwritten), 100000u);
  std::string message = error_of([&] { (void)data::read_dataset(unwritten); });
  EXPECT_CONTAINS(message, unwritten + ": observations: declares shape (100000000, 11)");
  EXPECT_CONTAINS(message, "4400000000 bytes");
  EXPECT_CONTAINS(message, "the file holds 0 bytes for it");

  // Chunked and compressed, only the first chunk written.
  const std::string partial = (dir / "partial.hdf5").string();
  {
    RawFile f(partial);
    write_valid_d4rl(f, 20);
    H5Ldelete(f.file, "observations", H5P_DEFAULT);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    const hsize_t chunk[2] = {1000, 11};
    H5Pset_chunk(dcpl, 2, chunk);
    H5Pset_deflate(dcpl, 4);
    const hsize_t dims[2] = {100000000, 11};
    hid_t space = H5Screate_simple(2, dims, nullptr);
    hid_t d = H5Dcreate2(f.file, "observations", H5T_NATIVE_FLOAT, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    std::vector<float> block(1000 * 11, 0.5f);
    const hsize_t start[2] = {0, 0};
    hid_t file_space = H5Dget_space(d);
    H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, chunk, nullptr);
    hid_t memory_space = H5Screate_simple(2, chunk, nullptr);
    H5Dwrite(d, H5T_NATIVE_FLOAT, memory_space, file_space, H5P_DEFAULT, block.data());
    H5Sclose(memory_space);
    H5Sclose(file_space);
    H5Dclose(d);
    H5Sclose(space);
    H5Pclose(dcpl);
  }
  message = error_of([&] { (void)data::read_dataset(partial); });
  EXPECT_CONTAINS(message, partial + ": observations: declares shape (100000000, 11)");
  EXPECT_CONTAINS(message, "in 100000 chunks, but the file holds 1 of them (truncated file?)");

  // An element count that overflows 64 bits.
  const std::string overflow = (dir / "overflow.hdf5").string();
  {
    RawFile f(overflow);
    write_valid_d4rl(f, 20);
    H5Ldelete(f.file, "rewards", H5P_DEFAULT);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    const hsize_t chunk[2] = {1, 1};
    H5Pset_chunk(dcpl, 2, chunk);
    f.write("rewards", H5T_NATIVE_FLOAT, nullptr, {hsize_t(1) << 40, (hsize_t(1) << 24) + 1}, dcpl);
    H5Pclose(dcpl);
  }
  message = error_of([&] { (void)data::read_dataset(overflow); });
  EXPECT_CONTAINS(message, overflow + ": rewards: declares shape (1099511627776, 16777217)");
  EXPECT_CONTAINS(message, "overflows");
}

TEST(DataHardening, AChunkStoredSmallerThanItsUncompressedDataIsRefused) {
  // A chunk index entry saying "deflate skipped" for a chunk of compressed bytes (one flipped
  // bit in the unchecksummed index makes it): HDF5 1.10 would read past its buffer.
  const TestDir dir("chunk_mask");
  const std::string path = (dir / "mask.hdf5").string();
  {
    RawFile f(path);
    write_valid_d4rl(f, 20);
    H5Ldelete(f.file, "rewards", H5P_DEFAULT);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    const hsize_t dims[1] = {20};
    H5Pset_chunk(dcpl, 1, dims);
    H5Pset_deflate(dcpl, 4);
    hid_t space = H5Screate_simple(1, dims, nullptr);
    hid_t d = H5Dcreate2(f.file, "rewards", H5T_NATIVE_FLOAT, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    const std::vector<unsigned char> stored(40, 7);  // 20 float32 need 80 bytes
    const hsize_t origin[1] = {0};
    ASSERT_GE(H5Dwrite_chunk(d, H5P_DEFAULT, 1u /* deflate skipped */, origin, stored.size(), stored.data()), 0);
    H5Dclose(d);
    H5Sclose(space);
    H5Pclose(dcpl);
  }
  const std::string message = error_of([&] { (void)data::read_dataset(path); });
  EXPECT_CONTAINS(message, path + ": rewards: the chunk at row 0 holds 40 bytes, fewer than the 80 its uncompressed data needs");
}

// Finds the dataspace dims (rows, width) as 8-byte little-endian integers in the file's bytes
// and replaces rows: the old-style object headers h5py and HDF5 write by default carry no
// checksum, so this is the file a byte editor (or a bad disk) makes.
bool patch_rows(const std::string& path, std::uint64_t rows, std::uint64_t width, std::uint64_t new_rows) {
  std::string bytes(fs::file_size(path), '\0');
  std::ifstream(path, std::ios::binary).read(bytes.data(), std::streamsize(bytes.size()));
  char pattern[16];
  std::memcpy(pattern, &rows, 8);
  std::memcpy(pattern + 8, &width, 8);
  int patched = 0;
  for (std::size_t at = bytes.find(std::string(pattern, 16)); at != std::string::npos;
       at = bytes.find(std::string(pattern, 16), at + 1)) {
    std::memcpy(bytes.data() + at, &new_rows, 8);
    ++patched;
  }
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  return patched > 0;
}

TEST(DataHardening, ASmallFileDeclaringHundredMillionRowsNamesKeyShapeAndBytesHeld) {
  const TestDir dir("patched");
  const std::string path = valid_d4rl_file(dir, "hopper_medium-v2.hdf5", 37);
  ASSERT_TRUE(patch_rows(path, 37, 11, 100000000));
  const std::string message = error_of([&] { read_validate_and_summarise(path); });
  EXPECT_CONTAINS(message, path + ": observations: declares shape (100000000, 11)");
  EXPECT_CONTAINS(message, "4400000000 bytes");
  EXPECT_EQ(message.find("out of memory"), std::string::npos) << message;
}

TEST(DataHardening, TheMemoryBudgetBoundsCompressedDataAndIsSetByEnvironment) {
  const TestDir dir("budget");
  const std::string path = (dir / "zeros.hdf5").string();
  {
    // 200 000 zero rows compress to almost nothing: 8.8 MB in memory from a file of ~50 KB.
    RawFile f(path);
    write_valid_d4rl(f, 20);
    H5Ldelete(f.file, "observations", H5P_DEFAULT);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    const hsize_t chunk[2] = {50000, 11};
    H5Pset_chunk(dcpl, 2, chunk);
    H5Pset_deflate(dcpl, 9);
    std::vector<float> zeros(200000 * 11, 0.0f);
    f.write("observations", H5T_NATIVE_FLOAT, zeros.data(), {200000, 11}, dcpl);
    H5Pclose(dcpl);
  }
  ::setenv("EDAC_MAX_DATASET_BYTES", "1000000", 1);
  std::string message = error_of([&] { (void)data::read_dataset(path); });
  ::unsetenv("EDAC_MAX_DATASET_BYTES");
  EXPECT_CONTAINS(message, path + ": observations: declares shape (200000, 11)");
  EXPECT_CONTAINS(message, "8800000 bytes in memory");
  EXPECT_CONTAINS(message, "EDAC_MAX_DATASET_BYTES");
  // Under the default budget it reads (and then fails on the other keys' 20 rows).
  message = error_of([&] { (void)data::read_dataset(path); });
  EXPECT_CONTAINS(message, "actions: has 20 rows, but observations has 200000");

  ::setenv("EDAC_MAX_DATASET_BYTES", "lots", 1);
  message = error_of([&] { (void)data::read_dataset(path); });
  ::unsetenv("EDAC_MAX_DATASET_BYTES");
  EXPECT_CONTAINS(message, "EDAC_MAX_DATASET_BYTES");
  EXPECT_CONTAINS(message, "lots");
}

// ---------------------------------------------------------------------------------------------
// float64 values outside float32's range

TEST(DataHardening, Float64OutsideFloat32RangeIsNotCalledNonFinite) {
  const TestDir dir("range");
  const std::string path = (dir / "hopper_medium-v2.hdf5").string();
  auto write_with = [&](const std::string& key, std::size_t index, double value) {
    RawFile f(path);
    write_valid_d4rl(f, 20, H5T_NATIVE_DOUBLE);
    std::vector<double> values(key == "observations" ? 20 * 11 : 20, 0.5);
    values[index] = value;
    H5Ldelete(f.file, key.c_str(), H5P_DEFAULT);
    f.write(key, H5T_NATIVE_DOUBLE, values.data(), key == "observations" ? std::vector<hsize_t>{20, 11} : std::vector<hsize_t>{20});
  };
  write_with("observations", 3 * 11 + 5, 1e300);
  EXPECT_EQ(error_of([&] { read_validate_and_summarise(path); }),
            path + ": observations: row 3, column 5: 1e+300 is outside float32 range");
  write_with("rewards", 7, -3.5e38);
  EXPECT_EQ(error_of([&] { read_validate_and_summarise(path); }),
            path + ": rewards: row 7: -3.5e+38 is outside float32 range");
  // Genuinely non-finite values keep their message; the largest float32 itself is in range.
  write_with("observations", 4 * 11 + 1, std::numeric_limits<double>::infinity());
  EXPECT_CONTAINS(error_of([&] { read_validate_and_summarise(path); }),
                  "observations: non-finite value inf at row 4, column 1");
  write_with("rewards", 2, double(std::numeric_limits<float>::max()));
  EXPECT_EQ(error_of([&] { read_validate_and_summarise(path); }), "");
}

// ---------------------------------------------------------------------------------------------
// Write failures carry their cause

TEST(DataHardening, WriteFailuresNameTheCause) {
  const TestDir dir("write");
  const std::string path = (dir / "out.hdf5").string();
  data::D4rlDataset d;
  d.rows = 20000;
  d.obs_dim = 11;
  d.act_dim = 3;
  Rng rng(7, "write_failure");
  for (int i = 0; i < 20000 * 11; ++i) d.observations.push_back(float(rng.uniform(-1, 1)));
  for (int i = 0; i < 20000 * 3; ++i) d.actions.push_back(float(rng.uniform(-1, 1)));
  d.rewards.assign(20000, 1.0f);
  d.terminals.assign(20000, 0);

  // A child with a 64 KiB file size limit and SIGXFSZ ignored: its writes fail with EFBIG,
  // as they would with ENOSPC on a full disk (root in a container ignores permissions).
  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipe_fds[0]);
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{64 * 1024, 64 * 1024};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    std::string message = "no error";
    try {
      data::write_d4rl(path, d);
    } catch (const Error& e) {
      message = e.what();
    } catch (...) {
      message = "not an edac::Error";
    }
    if (::write(pipe_fds[1], message.data(), message.size()) < 0) ::_exit(2);
    ::_exit(0);
  }
  ::close(pipe_fds[1]);
  std::string message;
  char buffer[4096];
  for (ssize_t n; (n = ::read(pipe_fds[0], buffer, sizeof(buffer))) > 0;) message.append(buffer, std::size_t(n));
  ::close(pipe_fds[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  std::printf("write failure: %s\n", message.c_str());
  EXPECT_CONTAINS(message, path + ": cannot write");
  EXPECT_CONTAINS(message, std::strerror(EFBIG));
  // Nothing half-written is left behind.
  EXPECT_FALSE(fs::exists(path));
  for (const auto& entry : fs::directory_iterator(dir.path)) ADD_FAILURE() << "left behind: " << entry.path();
}

// ---------------------------------------------------------------------------------------------
// Minari datasets

struct MinariEpisode {
  hsize_t steps = 4;
  hsize_t observation_rows = 5;  // steps + 1 when well formed
  hsize_t reward_rows = 4;
};

void write_minari_episode(RawFile& f, const std::string& group, const MinariEpisode& e) {
  f.group(group);
  std::vector<double> obs(e.observation_rows * 3, 0.5), act(e.steps * 2, 0.1), rew(e.reward_rows, 1.0);
  std::vector<std::uint8_t> term(e.steps, 0), trunc(e.steps, 0);
  if (e.steps) trunc[e.steps - 1] = 1;
  f.write(group + "/observations", H5T_NATIVE_DOUBLE, obs.data(), {e.observation_rows, 3});
  f.write(group + "/actions", H5T_NATIVE_DOUBLE, act.data(), {e.steps, 2});
  f.write(group + "/rewards", H5T_NATIVE_DOUBLE, rew.data(), {e.reward_rows});
  f.write(group + "/terminations", H5T_NATIVE_UINT8, term.data(), {e.steps});
  f.write(group + "/truncations", H5T_NATIVE_UINT8, trunc.data(), {e.steps});
}

TEST(DataHardening, MalformedMinariEpisodesGiveClearErrors) {
  const TestDir dir("minari");
  auto minari_file = [&](const std::string& name, const std::function<void(RawFile&)>& body) {
    const std::string path = (dir / name).string();
    RawFile f(path);
    write_minari_episode(f, "episode_0", {});
    body(f);
    return path;
  };
  // An episode that is a dataset, not a group.
  std::string path = minari_file("not_group.hdf5", [](RawFile& f) {
    const double x = 1;
    f.write("episode_1", H5T_NATIVE_DOUBLE, &x, {1});
  });
  std::string message = error_of([&] { (void)data::read_dataset(path); });
  EXPECT_CONTAINS(message, path + ": episode_1: is a dataset, not a group");

  // Episode ids that are not numbers, or too large for any integer, do not throw std::stoll's errors.
  path = minari_file("odd_names.hdf5", [](RawFile& f) {
    write_minari_episode(f, "episode_99999999999999999999999", {});
    write_minari_episode(f, "episode_x", {});
    write_minari_episode(f, "episode_10", {});
    write_minari_episode(f, "episode_2", {});
  });
  data::D4rlDataset d;
  ASSERT_EQ(error_of([&] { d = data::read_dataset(path); }), "");
  EXPECT_EQ(d.rows, 4 * 4);  // episode_x is not an episode

  // Mismatched lengths.
  path = minari_file("lengths.hdf5", [](RawFile& f) { write_minari_episode(f, "episode_1", {4, 5, 3}); });
  EXPECT_CONTAINS(error_of([&] { (void)data::read_dataset(path); }), path + ": episode_1/rewards: must have T = 4 values");

  // A huge declared size.
  path = minari_file("huge.hdf5", [](RawFile& f) {
    write_minari_episode(f, "episode_1", {});
    H5Ldelete(f.file, "episode_1/observations", H5P_DEFAULT);
    f.write("episode_1/observations", H5T_NATIVE_DOUBLE, nullptr, {1000000000, 3});
  });
  message = error_of([&] { (void)data::read_dataset(path); });
  EXPECT_CONTAINS(message, path + ": episode_1/observations: declares shape (1000000000, 3)");

  // A cycle inside an episode and an episode that is a second name of another: read once each.
  path = minari_file("cycle.hdf5", [](RawFile& f) {
    H5Lcreate_hard(f.file, "episode_0", f.file, "episode_0/self", H5P_DEFAULT, H5P_DEFAULT);
    H5Lcreate_hard(f.file, "/", f.file, "episode_0/root", H5P_DEFAULT, H5P_DEFAULT);
  });
  ASSERT_EQ(error_of([&] { d = data::read_dataset(path); }), "");
  EXPECT_EQ(d.rows, 4);

  // An episode behind an external link.
  const std::string target = minari_file("target.hdf5", [](RawFile&) {});
  path = minari_file("external.hdf5", [&](RawFile& f) {
    H5Lcreate_external(target.c_str(), "/episode_0", f.file, "episode_1", H5P_DEFAULT, H5P_DEFAULT);
  });
  EXPECT_CONTAINS(error_of([&] { (void)data::read_dataset(path); }), path + ": episode_1: is an external link");
}

// ---------------------------------------------------------------------------------------------
// Anything that is not a readable dataset file

TEST(DataHardening, NonHdf5InputsAndOddPathsGiveEdacErrors) {
  const TestDir dir("inputs");
  auto message_for = [&](const std::string& path) { return error_of([&] { read_validate_and_summarise(path); }); };
  std::ofstream(dir / "empty.hdf5").close();
  EXPECT_CONTAINS(message_for((dir / "empty.hdf5").string()), "not an HDF5 file");
  {
    std::ofstream out(dir / "noise.hdf5", std::ios::binary);
    Rng rng(1, "noise");
    for (int i = 0; i < 5000; ++i) out.put(char(rng.below(256)));
  }
  EXPECT_CONTAINS(message_for((dir / "noise.hdf5").string()), "not an HDF5 file");
  // A directory that is not a Minari dataset.
  fs::create_directories(dir / "not_minari");
  EXPECT_CONTAINS(message_for((dir / "not_minari").string()), "not_minari");
  // A path the file system rejects (std::filesystem throws its own error type there).
  const std::string long_path = (dir / std::string(5000, 'x')).string();
  EXPECT_CONTAINS(message_for(long_path), "xxxx");
  // A valid HDF5 file that is neither format.
  const std::string other = (dir / "other.hdf5").string();
  {
    RawFile f(other);
    f.text("hello", "world");
  }
  EXPECT_CONTAINS(message_for(other), "observations: is missing");
}

TEST(DataHardening, ValidateRefusesArraysThatDoNotMatchTheirDimensions) {
  data::D4rlDataset d;
  d.path = "memory";
  d.rows = 4;
  d.obs_dim = 2;
  d.act_dim = 0;  // a division by zero in the row/column of a bad action
  d.observations.assign(8, 0.0f);
  d.actions.assign(4, 0.5f);
  d.rewards.assign(4, 0.0f);
  d.terminals.assign(4, 0);
  EXPECT_CONTAINS(error_of([&] { data::validate(d); }), "memory: actions: holds 4 values");
  d.act_dim = 1;
  d.rewards.pop_back();
  EXPECT_CONTAINS(error_of([&] { data::validate(d); }), "memory: rewards: holds 3 values");
}

// ---------------------------------------------------------------------------------------------
// Seeded mutation run: truncations and byte flips of small valid files.

std::vector<char> file_bytes(const std::string& path) {
  std::vector<char> bytes(fs::file_size(path));
  std::ifstream(path, std::ios::binary).read(bytes.data(), std::streamsize(bytes.size()));
  return bytes;
}

TEST(DataHardening, MutatedFilesGiveAResultOrAnEdacErrorNeverACrash) {
  const TestDir dir("mutation");
  // A fixed seed by default, so the test is the same every run: libhdf5 itself (1.10.8) can
  // crash decoding some damaged datatype messages of files in HDF5's oldest format, which no
  // check of ours can prevent (edac writes the 1.8 format, whose headers are checksummed).
  // EDAC_MUTATION_SEED and EDAC_MUTATION_ROUNDS explore further.
  std::uint64_t seed = 20241215;
  if (const char* chosen = std::getenv("EDAC_MUTATION_SEED")) seed = std::strtoull(chosen, nullptr, 10);
  int rounds = 70;
  if (const char* chosen = std::getenv("EDAC_MUTATION_ROUNDS")) rounds = std::max(1, std::atoi(chosen));
  const bool verbose = std::getenv("EDAC_MUTATION_VERBOSE") != nullptr;
  std::printf("mutation seed %llu, %d rounds (EDAC_MUTATION_SEED, EDAC_MUTATION_ROUNDS choose others; "
              "EDAC_MUTATION_VERBOSE=1 names each case)\n",
              static_cast<unsigned long long>(seed), rounds);
  std::fflush(stdout);
  RecordProperty("mutation_seed", std::to_string(seed));

  // Three originals: edac's own writer (gzip, checksums), raw contiguous data with groups, a
  // cycle and links (as h5py writes without options), and a Minari file.
  struct Original {
    std::string name;
    std::vector<char> bytes;
  };
  std::vector<Original> originals;
  {
    const std::string written = (dir / "written.hdf5").string();
    data::D4rlDataset d;
    d.rows = 60;
    d.obs_dim = 4;
    d.act_dim = 2;
    for (int i = 0; i < 60 * 4; ++i) d.observations.push_back(0.01f * float(i));
    for (int i = 0; i < 60 * 2; ++i) d.actions.push_back(0.5f);
    d.rewards.assign(60, 1.0f);
    d.terminals.assign(60, 0);
    d.terminals[30] = 1;
    d.timeouts.assign(60, 0);
    d.has_timeouts = true;
    d.metadata = {{"env", "hopper"}, {"kind", "medium"}};
    data::WriteOptions options;
    options.chunk_rows = 16;
    data::write_d4rl(written, d, options);
    originals.push_back({"written", file_bytes(written)});

    const std::string raw = (dir / "raw.hdf5").string();
    {
      RawFile f(raw);
      write_valid_d4rl(f, 12);
      H5Lcreate_hard(f.file, "infos", f.file, "infos/self", H5P_DEFAULT, H5P_DEFAULT);
      H5Lcreate_soft("/metadata", f.file, "infos/soft", H5P_DEFAULT, H5P_DEFAULT);
      H5Lcreate_external("elsewhere.hdf5", "/", f.file, "infos/external", H5P_DEFAULT, H5P_DEFAULT);
    }
    originals.push_back({"raw", file_bytes(raw)});

    const std::string minari = (dir / "minari.hdf5").string();
    {
      RawFile f(minari);
      write_minari_episode(f, "episode_0", {});
      write_minari_episode(f, "episode_1", {3, 4, 3});
      H5Lcreate_hard(f.file, "episode_1", f.file, "episode_1/self", H5P_DEFAULT, H5P_DEFAULT);
    }
    originals.push_back({"minari", file_bytes(minari)});
  }
  for (const auto& o : originals) ASSERT_EQ(error_of([&] { read_validate_and_summarise((dir / (o.name + ".hdf5")).string()); }), "") << o.name;

  Rng rng(seed, "data_mutation");
  const std::string mutated_path = (dir / "mutated.hdf5").string();
  int cases = 0, errors = 0, read_fine = 0;
  for (int round = 0; round < rounds; ++round) {
    for (const auto& original : originals) {
      std::vector<char> bytes = original.bytes;
      std::string what = original.name;
      if (rng.below(2) == 0) {
        const std::size_t length = rng.below(bytes.size());
        bytes.resize(length);
        what += " cut at ";
        what += std::to_string(length);
      } else {
        const int flips = 1 + int(rng.below(4));
        for (int k = 0; k < flips; ++k) {
          const std::size_t at = rng.below(bytes.size());
          const char mask = char(1 + rng.below(255));
          bytes[at] = char(bytes[at] ^ mask);
          what += " flip ";
          what += std::to_string(at);
        }
      }
      if (verbose) {
        std::printf("  case %d: %s\n", cases, what.c_str());
        std::fflush(stdout);
      }
      std::ofstream(mutated_path, std::ios::binary | std::ios::trunc).write(bytes.data(), std::streamsize(bytes.size()));
      ++cases;
      try {
        read_validate_and_summarise(mutated_path);
        ++read_fine;
      } catch (const Error& e) {
        ++errors;
        EXPECT_CONTAINS(e.what(), mutated_path);
      } catch (const std::exception& e) {
        ADD_FAILURE() << what << ": not an edac::Error: " << e.what();
      } catch (...) {
        ADD_FAILURE() << what << ": an exception of unknown type";
      }
    }
  }
  std::printf("mutation: %d cases, %d edac errors, %d read and validated\n", cases, errors, read_fine);
  EXPECT_EQ(cases, 3 * rounds);
  EXPECT_GT(errors, 50);
}

}  // namespace
}  // namespace edac
