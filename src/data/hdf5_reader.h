// Internal to data/: an HDF5 file opened for reading, with typed reads that name the key and
// the problem, shared by the D4RL and Minari readers. Files are untrusted input: every
// declared size is checked against the bytes the file holds and a memory budget before
// anything is allocated (hdf5_storage_checks.cpp), no link or storage leads out of the file,
// and the group walk visits each object once.
#pragma once
#include <hdf5.h>

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "data/d4rl.h"
#include "data/hdf5_support.h"

namespace edac::data::hdf5 {

constexpr int kMaxGroupDepth = 64;

// An open dataset file. Throws edac::Error naming the file for a missing, non-HDF5 or
// unopenable file; every read names the key and the problem.
class Reader {
 public:
  explicit Reader(const std::string& file_path);

  const std::string path;

  hid_t file() const { return file_.get(); }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

  // Whether `key` names something, walking the path one link at a time (H5Lexists on "a/b"
  // fails when "a" is missing). An external link on the way is an error naming where it leads.
  bool exists(const std::string& key) const;

  // Opens `key`, which must be a group.
  Handle open_group(const std::string& key) const;

  // Opens `key`, which must be a dataset.
  Handle open_dataset(const std::string& key) const;

  // Reads a numeric dataset as float32. float64 (and other float types) are read as float64
  // and converted here, so a finite value outside float32's range is an error naming its row
  // and column rather than an infinity; integers are converted by HDF5.
  std::vector<float> floats(const std::string& key, std::vector<std::uint64_t>& dims);

  // Reads a flag dataset (bool enum, integer or float) and checks every value is 0 or 1.
  std::vector<std::uint8_t> flags(const std::string& key, std::vector<std::uint64_t>& dims);

  // A scalar dataset as text, or nullopt for non-scalars and what cannot be opened.
  std::optional<std::string> scalar_text(const std::string& key);

  // Counts `bytes` more against the memory budget (for copies a reader makes of what it read).
  void charge(const std::string& key, const std::string& what, std::uint64_t bytes);

  // Every dataset reachable from the root by hard links, in name order, each object once
  // under the first name the walk reaches it by, as h5py's visititems (and so D4RL's
  // get_dataset) visits them: a group linked inside itself is not a cycle to follow, and soft
  // and external links are not followed. Groups nested deeper than kMaxGroupDepth are an error.
  std::vector<ArrayInfo> list_arrays() const;

 private:
  struct Walk {
    const Reader* reader;
    std::set<std::string> visited;
    std::vector<ArrayInfo> arrays;
    std::string prefix;
    int depth;
    std::string error;  // set (and the iteration stopped) on the first problem
  };

  // The H5Literate callback: C code calls it, so nothing may be thrown through it.
  static herr_t walk_link(hid_t group, const char* name, const H5L_info_t* link, void* data) noexcept;

  static hid_t open_file(const std::string& path);

  std::string read_failure() const;

  // "file.hdf5:/observations" for an external link, or "another file" when it cannot be decoded.
  std::string external_target(const std::string& key, const H5L_info_t& link) const;

  Handle open_object(const std::string& key) const;

  // The element count of a dataset and its dims (empty for a scalar), refusing counts that
  // overflow 64 bits.
  std::uint64_t element_count(const std::string& key, hid_t dataset, std::vector<std::uint64_t>& dims) const;

  // Before anything is allocated for a dataset of `elements` elements: the bytes it declares
  // must be in the file (contiguous and compact data whole and inside the file; chunked data
  // with every chunk present), and `memory_per_element` bytes each must fit the budget.
  // Compressed chunks can legitimately be far smaller than their data, so for them the budget
  // is the bound.
  void check_storage(const std::string& key, hid_t dataset, hid_t type, const std::vector<std::uint64_t>& dims,
                     std::uint64_t elements, std::uint64_t memory_per_element);

#if H5_VERSION_GE(1, 10, 5)
  // Each chunk's entry in the chunk index (which no checksum covers): inside the file, and at
  // least as large as its data where no compressing filter applies to it. HDF5 1.10 reads a
  // chunk stored smaller than that past the end of its buffer (a chunk whose filter mask says
  // "not compressed" but that holds compressed bytes, as one flipped bit in the index makes).
  void check_chunks(const std::string& key, hid_t dataset, hid_t dcpl, const std::vector<std::uint64_t>& dims,
                    const std::vector<hsize_t>& chunk, std::size_t element_size) const;
#endif

  // "row 3, column 5" for element `index` of a dataset shaped `dims` (row alone for (N,) and
  // (N, 1)).
  static std::string position(const std::vector<std::uint64_t>& dims, std::uint64_t index, std::uint64_t per_row);

  // Reads a float dataset as float64 a block of rows at a time and converts it to float32.
  void read_as_float32(const std::string& key, hid_t dataset, const std::vector<std::uint64_t>& dims, std::uint64_t n,
                       float* out) const;

  std::uint64_t budget_;
  std::uint64_t used_ = 0;
  Handle file_;
  Handle lapl_;
  std::uint64_t file_size_ = 0;
};

}  // namespace edac::data::hdf5
