// The checks a Reader makes of a dataset's declared shape and storage before it allocates
// anything for it: an untrusted file may declare more than it holds, or point past its end.
#include <string>

#include "data/hdf5_reader.h"

namespace edac::data::hdf5 {

std::uint64_t Reader::element_count(const std::string& key, hid_t dataset, std::vector<std::uint64_t>& dims) const {
  dims.clear();
  Handle space(H5Dget_space(dataset), H5Sclose);
  if (!space.ok()) fail(key, "has an unreadable dataspace" + cause_suffix());
  const H5S_class_t cls = H5Sget_simple_extent_type(space.get());
  if (cls == H5S_NULL) return 0;
  if (cls == H5S_SCALAR) return 1;
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (cls != H5S_SIMPLE || rank < 0 || rank > H5S_MAX_RANK) fail(key, "has an unreadable dataspace" + cause_suffix());
  std::vector<hsize_t> extent(rank);
  if (rank > 0 && H5Sget_simple_extent_dims(space.get(), extent.data(), nullptr) < 0)
    fail(key, "has an unreadable dataspace" + cause_suffix());
  dims.assign(extent.begin(), extent.end());
  std::uint64_t n = 1;
  for (std::uint64_t d : dims) {
    if (__builtin_mul_overflow(n, d, &n))
      fail(key, "declares shape " + shape_text(dims) + ", whose element count overflows 64 bits (a corrupt file)");
  }
  return n;
}

void Reader::check_storage(const std::string& key, hid_t dataset, hid_t type,
                           const std::vector<std::uint64_t>& dims, std::uint64_t elements,
                           std::uint64_t memory_per_element) {
  const std::size_t element_size = H5Tget_size(type);
  if (element_size == 0) fail(key, "has an unreadable datatype" + cause_suffix());
  std::uint64_t file_bytes = 0, memory_bytes = 0;
  std::string declared = "declares shape ";
  declared += shape_text(dims);
  if (__builtin_mul_overflow(elements, std::uint64_t(element_size), &file_bytes) ||
      __builtin_mul_overflow(elements, memory_per_element, &memory_bytes))
    fail(key, declared + ", whose size in bytes overflows 64 bits (a corrupt file)");
  declared += " of ";
  declared += dtype_name(type);
  declared += " (";
  declared += std::to_string(file_bytes);
  declared += " bytes)";

  Handle dcpl(H5Dget_create_plist(dataset), H5Pclose);
  if (!dcpl.ok()) fail(key, "has unreadable storage properties" + cause_suffix());
  const H5D_layout_t layout = H5Pget_layout(dcpl.get());
  const std::uint64_t stored = H5Dget_storage_size(dataset);
  auto holds_too_little = [&](std::uint64_t held) {
    std::string message = declared;
    message += ", but the file holds ";
    message += std::to_string(held);
    message += " bytes for it (truncated or corrupt file?)";
    fail(key, message);
  };
  switch (layout) {
    case H5D_COMPACT:
      if (stored < file_bytes) holds_too_little(stored);
      break;
    case H5D_CONTIGUOUS: {
      const int external_files = H5Pget_external_count(dcpl.get());
      if (external_files != 0) {
        char name[1024] = {};
        off_t offset = 0;
        hsize_t size = 0;
        if (external_files > 0) H5Pget_external(dcpl.get(), 0, sizeof(name) - 1, name, &offset, &size);
        std::string message = "stores its data in an external file (";
        message += name;
        message += "); edac reads only data stored in the file itself";
        fail(key, message);
      }
      if (stored < file_bytes) holds_too_little(stored);
      const haddr_t offset = H5Dget_offset(dataset);
      if (offset == HADDR_UNDEF) holds_too_little(0);
      if (offset > file_size_ || file_bytes > file_size_ - offset) {
        std::string message = declared;
        message += " at byte ";
        message += std::to_string(offset);
        message += ", past the end of the ";
        message += std::to_string(file_size_);
        message += "-byte file (truncated file?)";
        fail(key, message);
      }
      break;
    }
    case H5D_CHUNKED: {
      std::vector<hsize_t> chunk(dims.size() > 0 ? dims.size() : 1);
      const int chunk_rank = H5Pget_chunk(dcpl.get(), int(chunk.size()), chunk.data());
      if (chunk_rank != int(dims.size())) fail(key, "has an unreadable chunk shape" + cause_suffix());
      std::uint64_t chunks = elements == 0 ? 0 : 1;
      for (std::size_t i = 0; i < dims.size() && chunks > 0; ++i) {
        if (chunk[i] == 0) fail(key, "has a chunk shape with a zero dimension (a corrupt file)");
        const std::uint64_t along = dims[i] / chunk[i] + (dims[i] % chunk[i] != 0);
        if (__builtin_mul_overflow(chunks, along, &chunks)) fail(key, declared + " in more chunks than 64 bits count");
      }
#if H5_VERSION_GE(1, 10, 5)
      Handle space(H5Dget_space(dataset), H5Sclose);
      hsize_t held = 0;
      if (H5Dget_num_chunks(dataset, space.get(), &held) < 0) fail(key, "has an unreadable chunk index" + cause_suffix());
      if (held < chunks) {
        std::string message = declared;
        message += " in ";
        message += std::to_string(chunks);
        message += " chunks, but the file holds ";
        message += std::to_string(held);
        message += " of them (truncated file?)";
        fail(key, message);
      }
      check_chunks(key, dataset, dcpl.get(), dims, chunk, element_size);
#endif
      if (stored > file_size_) {
        std::string message = "has chunks of ";
        message += std::to_string(stored);
        message += " bytes in all, more than the ";
        message += std::to_string(file_size_);
        message += "-byte file (a corrupt chunk index)";
        fail(key, message);
      }
      if (H5Pget_nfilters(dcpl.get()) == 0 && stored < file_bytes) holds_too_little(stored);
      break;
    }
    case H5D_VIRTUAL:
      fail(key, "is a virtual dataset mapping other datasets; edac reads only data stored in the file itself");
    default: fail(key, "has an unknown storage layout" + cause_suffix());
  }
  charge(key, declared, memory_bytes);
}

#if H5_VERSION_GE(1, 10, 5)
void Reader::check_chunks(const std::string& key, hid_t dataset, hid_t dcpl,
                          const std::vector<std::uint64_t>& dims, const std::vector<hsize_t>& chunk,
                          std::size_t element_size) const {
  std::uint64_t chunk_bytes = element_size;
  for (hsize_t extent : chunk)
    if (__builtin_mul_overflow(chunk_bytes, std::uint64_t(extent), &chunk_bytes))
      fail(key, "has a chunk shape whose size overflows 64 bits (a corrupt file)");
  const int filter_count = H5Pget_nfilters(dcpl);
  if (filter_count < 0) fail(key, "has an unreadable filter pipeline" + cause_suffix());
  std::vector<H5Z_filter_t> filters;
  for (int i = 0; i < filter_count && i < 32; ++i) {
    unsigned flags = 0, config = 0;
    std::size_t values = 0;
    filters.push_back(H5Pget_filter2(dcpl, unsigned(i), &flags, &values, nullptr, 0, nullptr, &config));
  }
  std::vector<hsize_t> offset(dims.size(), 0);
  while (true) {
    unsigned mask = 0;
    haddr_t address = HADDR_UNDEF;
    hsize_t size = 0;
    if (H5Dget_chunk_info_by_coord(dataset, offset.data(), &mask, &address, &size) < 0)
      fail(key, "has an unreadable chunk index" + cause_suffix());
    auto chunk_problem = [&](const std::string& what) {
      std::string message = "the chunk at row ";
      message += std::to_string(offset.empty() ? 0 : offset[0]);
      message += " ";
      message += what;
      fail(key, message);
    };
    if (address == HADDR_UNDEF || size == 0) chunk_problem("is missing (truncated file?)");
    if (address > file_size_ || size > file_size_ - address) {
      std::string what = "lies past the end of the ";
      what += std::to_string(file_size_);
      what += "-byte file (truncated file?)";
      chunk_problem(what);
    }
    // Which filters apply to this chunk, and whether one of them changes its size.
    std::uint64_t checksum_bytes = 0;
    bool compressed = false;
    for (std::size_t i = 0; i < filters.size(); ++i) {
      if (mask & (1u << i)) continue;  // skipped when written
      if (filters[i] == H5Z_FILTER_FLETCHER32) checksum_bytes += 4;
      else if (filters[i] != H5Z_FILTER_SHUFFLE) compressed = true;
    }
    if (!compressed && size < chunk_bytes + checksum_bytes) {
      std::string what = "holds ";
      what += std::to_string(size);
      what += " bytes, fewer than the ";
      what += std::to_string(chunk_bytes + checksum_bytes);
      what += " its uncompressed data needs (a corrupt chunk index)";
      chunk_problem(what);
    }
    // The next chunk, the last dimension fastest; done after the last.
    std::size_t axis = dims.size();
    while (true) {
      if (axis == 0) return;
      --axis;
      if (chunk[axis] < dims[axis] - offset[axis]) {
        offset[axis] += chunk[axis];
        break;
      }
      offset[axis] = 0;
    }
  }
}
#endif

}  // namespace edac::data::hdf5
