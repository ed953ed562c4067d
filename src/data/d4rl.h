// The D4RL HDF5 format (docs/d4rl.md#hdf5-layout), read as D4RL's get_dataset reads it and
// written so D4RL and h5py load our files. Flat datasets at the root (observations, actions,
// next_observations, rewards, terminals, timeouts), nested groups for infos/* and metadata/*.
// float32 or float64 arrays, rewards and flags shaped (N,) or (N, 1), flags as h5py bools
// (an int8 enum FALSE/TRUE), integers or 0/1 floats.
#pragma once
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace edac::data {

// One dataset found in the file.
struct ArrayInfo {
  std::string key;                   // "observations", "infos/qpos", "metadata/algorithm", ...
  std::vector<std::uint64_t> shape;  // empty for a scalar
  std::string dtype;                 // float32, float64, bool, int8 ... int64, uint8 ... uint64, string, other
};

// A numeric dataset under metadata/. D4RL's medium and expert files hold their behaviour
// policy's weights there (metadata/policy/fc0/weight, …: docs/d4rl.md#behaviour-policy-metadata)
// and the checkpoint they came from (metadata/iteration, a scalar int32).
struct MetadataArray {
  enum class Type { float32, int32 };
  Type type = Type::float32;
  std::vector<std::uint64_t> shape;  // empty for a scalar; at most 2 dimensions
  std::vector<double> values;        // row-major, as many as the shape holds
};

struct D4rlDataset {
  std::string path;
  std::int64_t rows = 0;
  int obs_dim = 0;
  int act_dim = 0;
  // Row-major float32 copies of the main arrays (whatever the stored type).
  std::vector<float> observations, actions, rewards, next_observations;
  std::vector<std::uint8_t> terminals, timeouts;
  bool has_next_observations = false;
  bool has_timeouts = false;
  // infos/*, when present.
  std::vector<float> qpos, qvel, action_log_probs;
  int nq = 0, nv = 0;
  // metadata/* scalars as text (strings as they are, numbers printed), keyed below metadata/
  // ("algorithm", "policy/nonlinearity").
  std::map<std::string, std::string> metadata;
  // metadata/* numeric arrays of 1 or 2 dimensions, read as float32 (read_d4rl; one that cannot
  // be is left out here, and still listed in `arrays`), and numeric datasets to write, scalars
  // among them. Not a round trip: read_d4rl gives scalars as text in `metadata` and every array
  // as float32. A key may be in one of the two maps only, and no key may be a group that holds
  // another ("policy" beside "policy/fc0/weight").
  std::map<std::string, MetadataArray> metadata_arrays;
  std::vector<ArrayInfo> arrays;  // everything in the file, in walk order
  std::string env, kind, version;  // from metadata/env, metadata/kind or the file name; may be empty
};

// Reads a D4RL-format file. Throws edac::Error naming the file, the key and the problem for a
// missing or unreadable file, a missing required key (observations, actions, rewards,
// terminals), a wrong rank or length, a non-numeric dtype, an empty dataset, a corrupt chunk,
// a declared size the file does not hold or the memory budget (EDAC_MAX_DATASET_BYTES) does
// not allow, a key reached through an external link, or a finite float64 value outside float32's
// range; any other failure (std::bad_alloc, ...) becomes an edac::Error naming the file too.
// Other values are checked by validate(), not here. docs/datasets.md#damaged-and-hostile-files
D4rlDataset read_d4rl(const std::string& path);

// Expected dimensions from an environment, if known.
struct ExpectedDims {
  int obs_dim = 0;
  int act_dim = 0;
  int nq = 0, nv = 0;
};

// Checks values: arrays sized rows × their width, finite everywhere, actions within [−1, 1]
// (max_action), flags 0 or 1, dimensions as expected. Throws edac::Error naming the key and the
// first bad row.
void validate(const D4rlDataset& dataset, const std::optional<ExpectedDims>& expected = std::nullopt,
              double max_action = 1.0);

struct WriteOptions {
  int gzip_level = 4;     // D4RL's scripts write compression='gzip'
  bool checksum = true;   // Fletcher-32 per chunk: flipped bits become read errors
  std::size_t chunk_rows = 16384;
};

// Writes `dataset` (observations, actions, next_observations, rewards, terminals, timeouts,
// infos/qpos, infos/qvel, infos/action_log_probs when present, metadata/* text as scalar
// strings and metadata_arrays as float32 or int32 datasets) to `path`, in HDF5 1.8's
// checksummed format, through a temporary file that is
// renamed into place when complete, so an existing file is never left half-written. A failure
// throws edac::Error naming the key and its cause ("No space left on device").
void write_d4rl(const std::string& path, const D4rlDataset& dataset, const WriteOptions& options = {});

// env, kind and version from a D4RL file name such as hopper_medium_replay-v2.hdf5 or an id
// such as hopper-medium-replay-v2 (empty strings where it does not parse).
struct DatasetName {
  std::string env, kind, version;
};
DatasetName parse_dataset_name(const std::string& path_or_id);

// D4RL's dataset kinds for the Gym-MuJoCo tasks (random, medium, expert, medium-expert,
// medium-replay, full-replay).
const std::vector<std::string>& dataset_kinds();

}  // namespace edac::data
