#include "io/torch_archive.h"

#include <algorithm>
#include <limits>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/strings.h"

namespace nco::io {

namespace pk = pickle;

namespace {

struct StorageInfo {
  StorageType type;
  const char* name;
  std::size_t size;
};

const StorageInfo kStorages[] = {
    {StorageType::Float, "FloatStorage", 4},    {StorageType::Double, "DoubleStorage", 8},
    {StorageType::Long, "LongStorage", 8},      {StorageType::Int, "IntStorage", 4},
    {StorageType::Bool, "BoolStorage", 1},      {StorageType::Byte, "ByteStorage", 1},
    {StorageType::Char, "CharStorage", 1},      {StorageType::Short, "ShortStorage", 2},
    {StorageType::Half, "HalfStorage", 2},      {StorageType::BFloat16, "BFloat16Storage", 2},
};

const StorageInfo& info(StorageType t) {
  for (const auto& s : kStorages) {
    if (s.type == t) return s;
  }
  return kStorages[0];
}

// _rebuild_parameter(tensor, requires_grad, hooks) wraps the tensor of an nn.Parameter.
const pk::Value& unwrap_parameter(const pk::Value& v) {
  if (v.is_call_of("torch._utils", "_rebuild_parameter") && !v.items.empty()) return *v.items[0];
  return v;
}

}  // namespace

std::size_t storage_element_size(StorageType t) { return info(t).size; }
std::string storage_type_name(StorageType t) { return info(t).name; }

TorchArchiveReader::TorchArchiveReader(std::string bytes, std::string context) : context_(std::move(context)) {
  bytes_ = std::make_shared<const std::string>(std::move(bytes));
  if (bytes_->size() < 4 || bytes_->compare(0, 4, "PK\x03\x04") != 0) {
    throw DataError(context_ + ": not a PyTorch zip checkpoint (legacy torch.save files without "
                               "_use_new_zipfile_serialization are not supported; re-save them with torch >= 1.6)");
  }
  zip_ = std::make_shared<const ZipReader>(*bytes_, context_);
  const ZipEntry* pkl = nullptr;
  for (const auto& e : zip_->entries()) {
    if (ends_with(e.name, "/data.pkl") && std::count(e.name.begin(), e.name.end(), '/') == 1) {
      pkl = &e;
      break;
    }
  }
  if (!pkl) throw DataError(context_ + ": not a PyTorch checkpoint (no <archive>/data.pkl)");
  prefix_ = pkl->name.substr(0, pkl->name.size() - std::string("data.pkl").size());
  doc_ = std::make_shared<const pk::Document>(pk::Document::parse(zip_->read(*pkl), context_ + " (data.pkl)"));
}

TorchArchiveReader TorchArchiveReader::open(const std::string& path) { return TorchArchiveReader(read_file(path), path); }

bool TorchArchiveReader::is_tensor(const pk::Value& v) {
  return unwrap_parameter(v).is_call_of("torch._utils", "_rebuild_tensor_v2");
}

TensorRecord TorchArchiveReader::tensor(const pk::Value& value, const std::string& where) const {
  const pk::Value& v = unwrap_parameter(value);
  if (!v.is_call_of("torch._utils", "_rebuild_tensor_v2") || v.items.size() < 4) {
    throw DataError(context_ + ": " + where + ": expected a tensor, got " + pk::describe(v));
  }
  const std::string at = context_ + ": " + where;
  const pk::Value& pid_value = *v.items[0];
  if (pid_value.kind != pk::Kind::PersistentId) throw DataError(at + ": tensor storage is not a persistent id");
  const auto& pid = pk::sequence(*pid_value.pid, 5, at + " storage id");
  if (pid[0]->kind != pk::Kind::Str || pid[0]->text != "storage" || pid[1]->kind != pk::Kind::Global ||
      pid[2]->kind != pk::Kind::Str) {
    throw DataError(at + ": malformed storage id");
  }
  TensorRecord r;
  bool known = false;
  for (const auto& s : kStorages) {
    if (pid[1]->text == "torch" && pid[1]->name == s.name) {
      r.type = s.type;
      known = true;
    }
  }
  if (!known) throw DataError(at + ": unsupported storage type " + pid[1]->qualified_name());
  r.key = pid[2]->text;
  r.storage_numel = pk::integer(*pid[4], at + " storage size");
  r.offset = pk::integer(*v.items[1], at + " storage offset");
  for (const auto* d : pk::sequence(*v.items[2], at + " size")) r.size.push_back(pk::integer(*d, at + " size"));
  for (const auto* d : pk::sequence(*v.items[3], at + " stride")) r.stride.push_back(pk::integer(*d, at + " stride"));
  if (r.size.size() != r.stride.size()) throw DataError(at + ": size and stride ranks differ");

  auto& cached = storages_[r.key];
  if (!cached) {
    const ZipEntry* e = zip_->find(prefix_ + "data/" + r.key);
    if (!e) throw DataError(at + ": storage record data/" + r.key + " is missing from the archive");
    cached = std::make_shared<const std::string>(zip_->read(*e));
  }
  r.bytes = *cached;
  const auto elem = static_cast<int64_t>(storage_element_size(r.type));
  if (r.storage_numel < 0 || static_cast<int64_t>(r.bytes.size()) != r.storage_numel * elem) {
    throw DataError(at + ": storage data/" + r.key + " has " + std::to_string(r.bytes.size()) + " bytes, expected " +
                    std::to_string(r.storage_numel) + " elements of " + std::to_string(elem));
  }
  // The furthest element any index reaches must lie inside the storage.
  int64_t last = r.offset;
  bool empty = false;
  for (std::size_t i = 0; i < r.size.size(); ++i) {
    if (r.size[i] < 0 || r.stride[i] < 0) throw DataError(at + ": negative size or stride");
    if (r.size[i] == 0) empty = true;
    else if (r.stride[i] > 0 && r.size[i] - 1 > (std::numeric_limits<int64_t>::max() - last) / r.stride[i]) {
      throw DataError(at + ": tensor extent overflows");
    } else {
      last += (r.size[i] - 1) * r.stride[i];
    }
  }
  if (r.offset < 0 || (!empty && last >= r.storage_numel)) {
    throw DataError(at + ": tensor reaches past the end of its storage");
  }
  return r;
}

std::vector<std::pair<std::string, const pk::Value*>> TorchArchiveReader::items(const pk::Value& v,
                                                                                const std::string& where) const {
  const bool dict = v.kind == pk::Kind::Dict || v.is_call_of("collections", "OrderedDict");
  if (!dict) throw DataError(context_ + ": " + where + ": expected a dict, got " + pk::describe(v));
  std::vector<std::pair<std::string, const pk::Value*>> out;
  for (const auto& [k, value] : v.entries) {
    if (k->kind != pk::Kind::Str) throw DataError(context_ + ": " + where + ": a key is not a string");
    out.emplace_back(k->text, value);
  }
  return out;
}

void TorchArchiveWriter::tensor(StorageType type, const std::vector<int64_t>& size, std::string_view bytes) {
  const std::string key = std::to_string(storages_.size());
  storages_.emplace_back(bytes);
  const auto numel = static_cast<int64_t>(bytes.size() / storage_element_size(type));
  std::vector<int64_t> stride(size.size(), 1);
  for (std::size_t i = size.size(); i-- > 1;) stride[i - 1] = stride[i] * size[i];
  auto& w = pickle_;
  w.global("torch._utils", "_rebuild_tensor_v2");
  w.mark();
  w.mark().str("storage").global("torch", storage_type_name(type)).str(key).str("cpu").integer(numel).tuple();
  w.persistent_id();
  w.integer(0);
  w.mark();
  for (auto d : size) w.integer(d);
  w.tuple();
  w.mark();
  for (auto s : stride) w.integer(s);
  w.tuple();
  w.boolean(false);
  ordered_dict();  // backward hooks
  w.tuple();
  w.reduce();
}

void TorchArchiveWriter::ordered_dict() { pickle_.global("collections", "OrderedDict").empty_tuple().reduce(); }

std::string TorchArchiveWriter::finish(const std::string& name) {
  ZipWriter zip;
  zip.add(name + "/data.pkl", pickle_.finish());
  for (std::size_t i = 0; i < storages_.size(); ++i) zip.add(name + "/data/" + std::to_string(i), storages_[i]);
  zip.add(name + "/version", "3\n");
  return zip.finish();
}

}  // namespace nco::io
