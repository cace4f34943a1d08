// PyTorch's zip checkpoint format (torch.save since 1.6), read and written without LibTorch:
// an archive "<name>/data.pkl" (a pickle whose tensors are _rebuild_tensor_v2 calls on
// persistent storage ids), the raw storages "<name>/data/<key>" and "<name>/version".
// LibTorch's own unpickler rejects the OrderedDict state dicts the official code saves; this
// reader takes any pickle of dicts, lists and tensors, and the writer produces files that
// Python's torch.load reads (plain dicts, OrderedDicts, numbers, strings and tensors).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "io/pickle.h"
#include "io/zip.h"

namespace nco::io {

enum class StorageType { Float, Double, Long, Int, Bool, Byte, Char, Short, Half, BFloat16 };

std::size_t storage_element_size(StorageType t);
/// "FloatStorage", ...
std::string storage_type_name(StorageType t);

/// One tensor of an archive: where its elements live and how they are laid out.
struct TensorRecord {
  StorageType type = StorageType::Float;
  std::string key;              ///< storage record name ("0", "1", ...)
  int64_t storage_numel = 0;
  int64_t offset = 0;           ///< in elements
  std::vector<int64_t> size;
  std::vector<int64_t> stride;
  std::string_view bytes;       ///< the whole storage (owned by the archive)
};

class TorchArchiveReader {
 public:
  /// Parses `bytes` (kept alive by the reader). Throws DataError naming `context`.
  TorchArchiveReader(std::string bytes, std::string context);
  static TorchArchiveReader open(const std::string& path);

  const pickle::Value& root() const { return doc_->root(); }
  const std::string& context() const { return context_; }

  /// Whether `v` is a pickled tensor (a _rebuild_tensor_v2 call, possibly in a _rebuild_parameter).
  static bool is_tensor(const pickle::Value& v);
  /// Its record, with bounds checked against the storage. Throws DataError naming `where`.
  TensorRecord tensor(const pickle::Value& v, const std::string& where) const;

  /// Entries of a dict or OrderedDict, in order, with string keys. Throws DataError otherwise.
  std::vector<std::pair<std::string, const pickle::Value*>> items(const pickle::Value& v, const std::string& where) const;

 private:
  std::shared_ptr<const std::string> bytes_;
  std::shared_ptr<const ZipReader> zip_;
  std::shared_ptr<const pickle::Document> doc_;
  std::string context_;
  std::string prefix_;  ///< "<archive name>/"
  /// Storage bytes by key, read from the zip on first use.
  mutable std::map<std::string, std::shared_ptr<const std::string>> storages_;
};

/// Builds an archive: storages are added as they are emitted into the pickle stream.
class TorchArchiveWriter {
 public:
  TorchArchiveWriter() = default;

  /// The pickle being written; Python reads it with torch.load.
  pickle::Writer& pickle() { return pickle_; }

  /// Emits a tensor value (a contiguous copy: `bytes` holds numel elements in C order).
  void tensor(StorageType type, const std::vector<int64_t>& size, std::string_view bytes);

  /// Emits `collections.OrderedDict()` ready to receive items (mark + key/value pairs + setitems).
  void ordered_dict();

  /// The finished archive; `name` is the top folder inside the zip (torch.save uses the file stem).
  std::string finish(const std::string& name);

 private:
  pickle::Writer pickle_;
  std::vector<std::string> storages_;
};

}  // namespace nco::io
