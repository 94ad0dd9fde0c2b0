#pragma once
/// @file NumPy .npz archives (a zip of .npy arrays), so that Python users can
/// `numpy.load("volumes.npz")`. Arrays are C-ordered; volumes are stored [z, y, x(, channel)].

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace semfuse::io {

/// One array: dtype descriptor ("<f4", "<u1", "<u4", "<f8", "<i4", "<u2"), shape, raw bytes.
struct NpyArray {
  std::string dtype;
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;

  int64_t numElements() const;
  template <typename T>
  std::vector<T> as() const;  ///< copies the data; throws std::invalid_argument on dtype mismatch
};

/// Collects named arrays and writes them as one .npz. T is float, double, uint8_t, uint16_t,
/// uint32_t or int32_t. Both adders throw std::invalid_argument when the shape does not match the
/// number of values or the name is empty; adding a name again replaces the array.
class NpzWriter {
 public:
  /// Adds an array that the writer keeps: pass an rvalue to hand it over without a copy.
  template <typename T>
  void add(const std::string& name, const std::vector<int64_t>& shape, std::vector<T> data);
  /// Adds an array without copying it; `data` must stay alive and unchanged until write() —
  /// volumes are hundreds of MB, and a copy costs as much as compressing them.
  template <typename T>
  void addView(const std::string& name, const std::vector<int64_t>& shape, const std::vector<T>& data);
  /// Writes the C-ordered values of slices [first, first + count) of an array's first dimension
  /// to `out`.
  template <typename T>
  using SliceFill = std::function<void(int64_t first, int64_t count, T* out)>;
  /// Adds an array whose values `fill` produces while the archive is written, a few slices at a
  /// time — for an array too large to hold beside the others, cut on demand from sparse
  /// storage. `fill` is called from several threads at once, for distinct slices; entries given
  /// the same `fill` object are generated and deflated once.
  template <typename T>
  void addGenerated(const std::string& name, const std::vector<int64_t>& shape,
                    std::shared_ptr<const SliceFill<T>> fill);
  /// Writes all arrays (deflate-compressed) to `path` through a temporary file and a rename.
  /// Throws core::IoError naming the path on failure.
  void write(const std::string& path) const;

 private:
  struct Entry {
    const char* dtype;
    std::vector<int64_t> shape;
    std::shared_ptr<const void> owner;  ///< keeps added (not viewed) data, or the generator, alive
    const uint8_t* data;                ///< null for a generated entry
    size_t bytes;
    /// Generated entries: writes the bytes of slices [first, first + count) to `out`.
    std::function<void(int64_t first, int64_t count, uint8_t* out)> generate;
  };
  template <typename T>
  void insert(const std::string& name, const std::vector<int64_t>& shape, const std::vector<T>& data,
              std::shared_ptr<const void> owner);
  std::map<std::string, Entry> entries_;
};

/// The header of one .npy file: dtype, shape, and where its C-ordered data lies.
struct NpyHeader {
  std::string dtype;
  std::vector<int64_t> shape;
  size_t data_offset = 0;  ///< bytes from the start of the file
  size_t data_bytes = 0;
};
/// Parses the .npy file held in `file` (`size` bytes, data included); throws std::runtime_error
/// with the reason when it is not a little-endian C-ordered .npy of a supported dtype or its size
/// does not match the shape.
NpyHeader parseNpyHeader(const uint8_t* file, size_t size);

/// Writes one float32 array as an uncompressed .npy file, atomically (temporary file + rename).
/// Throws std::invalid_argument when the shape does not match the data, core::IoError naming
/// the path when it cannot be written.
void writeNpy(const std::string& path, const std::vector<int64_t>& shape, const std::vector<float>& data);

/// A float32 .npy file mapped read-only into memory: random access to arrays larger than one
/// wants to hold, through the page cache (pages are read when touched and can be dropped again).
class MappedNpy {
 public:
  /// Throws core::IoError naming the file when it cannot be opened or is not a float32 .npy.
  explicit MappedNpy(const std::string& path);
  ~MappedNpy();
  MappedNpy(const MappedNpy&) = delete;
  MappedNpy& operator=(const MappedNpy&) = delete;

  const std::vector<int64_t>& shape() const { return header_.shape; }
  const float* data() const;

 private:
  std::string path_;
  void* map_ = nullptr;
  size_t size_ = 0;
  NpyHeader header_;
};

/// Reads every array of an .npz file, or with `only` just those arrays (others, of any dtype,
/// are skipped unread). Throws core::IoError naming the file if it is missing, not a zip, or an
/// array read is not a little-endian C-ordered .npy of a supported dtype.
std::map<std::string, NpyArray> readNpz(const std::string& path, const std::set<std::string>& only = {});

}  // namespace semfuse::io
