#include <catch2/catch.hpp>

#include <cstring>

#include "core/atomic_file.h"
#include "core/error.h"
#include "io/binary.h"
#include "io/torch_archive.h"
#include "io/zip.h"
#include "support/temp_dir.h"

using namespace nco;
using namespace nco::io;

namespace {

const std::string kWeights = std::string(NCO_TEST_DATA_DIR) + "/../golden/mtpomo/weights.pt";

float first_float(const TensorRecord& r) {
  float v;
  std::memcpy(&v, r.bytes.data() + r.offset * 4, 4);
  return v;
}

// An archive of one float tensor with the given size/stride/offset over a 4-element storage.
std::string one_tensor_archive(std::vector<int64_t> size, std::string storage_bytes, int64_t numel_claim = 4) {
  TorchArchiveWriter w;
  auto& p = w.pickle();
  p.empty_dict().mark().str("t");
  p.global("torch._utils", "_rebuild_tensor_v2");
  p.mark();
  p.mark().str("storage").global("torch", "FloatStorage").str("0").str("cpu").integer(numel_claim).tuple().persistent_id();
  p.integer(0).mark();
  for (auto d : size) p.integer(d);
  p.tuple().mark();
  for (std::size_t i = 0; i < size.size(); ++i) p.integer(1);
  p.tuple().boolean(false);
  w.ordered_dict();
  p.tuple().reduce().setitems();
  // Put the storage in by hand (the writer's tensor() would add a consistent one).
  ZipWriter zip;
  zip.add("a/data.pkl", p.finish());
  zip.add("a/data/0", storage_bytes);
  zip.add("a/version", "3\n");
  return zip.finish();
}

}  // namespace

TEST_CASE("the official weights file reads as named tensor records") {
  const TorchArchiveReader archive = TorchArchiveReader::open(kWeights);
  const auto items = archive.items(archive.root(), "weights");
  REQUIRE(items.size() == 35);  // MTPOMO with 2 encoder layers: 4 + 2 x 13 + 5
  CHECK(items.front().first == "encoder.embedding_depot.weight");
  const TensorRecord r = archive.tensor(*items.front().second, items.front().first);
  CHECK(r.type == StorageType::Float);
  CHECK(r.size == std::vector<int64_t>{128, 2});
  CHECK(r.stride == std::vector<int64_t>{2, 1});
  CHECK(r.bytes.size() == 128 * 2 * 4);
}

TEST_CASE("an official checkpoint dict: OrderedDict state, Counter milestones, Adam state") {
  const TorchArchiveReader archive =
      TorchArchiveReader::open(std::string(NCO_TEST_DATA_DIR) + "/../golden/mtpomo/checkpoint_official.pt");
  const auto& root = archive.root();
  REQUIRE(root.find("model_state_dict"));
  CHECK(root.find("model_state_dict")->is_call_of("collections", "OrderedDict"));
  CHECK(archive.items(*root.find("model_state_dict"), "msd").size() == 35);
  CHECK(pickle::integer(*root.find("epoch"), "epoch") == 15);
  const auto* scheduler = root.find("scheduler_state_dict");
  REQUIRE(scheduler);
  CHECK(scheduler->find("milestones")->is_call_of("collections", "Counter"));
}

TEST_CASE("archives we write read back") {
  TorchArchiveWriter w;
  const float values[6] = {1, 2, 3, 4, 5, 6};
  w.pickle().empty_dict().mark().str("x");
  w.tensor(StorageType::Float, {2, 3}, std::string_view(reinterpret_cast<const char*>(values), sizeof values));
  w.pickle().str("n").integer(3).setitems();
  const TorchArchiveReader back(w.finish("thing"), "thing.pt");
  const auto items = back.items(back.root(), "root");
  REQUIRE(items.size() == 2);
  const TensorRecord r = back.tensor(*items[0].second, "x");
  CHECK(r.size == std::vector<int64_t>{2, 3});
  CHECK(r.stride == std::vector<int64_t>{3, 1});
  CHECK(first_float(r) == 1.0f);
  CHECK_FALSE(TorchArchiveReader::is_tensor(*items[1].second));
}

TEST_CASE("corrupt archives are data errors naming the file and the tensor") {
  const std::string four_floats(16, '\0');
  CHECK_NOTHROW(TorchArchiveReader(one_tensor_archive({4}, four_floats), "ok.pt").tensor(
      *TorchArchiveReader(one_tensor_archive({4}, four_floats), "ok.pt").root().find("t"), "t"));
  const TorchArchiveReader past(one_tensor_archive({5}, four_floats), "past.pt");
  CHECK_THROWS_WITH(past.tensor(*past.root().find("t"), "t"), Catch::Contains("past.pt: t: tensor reaches past the end"));
  const TorchArchiveReader short_storage(one_tensor_archive({4}, std::string(12, '\0')), "short.pt");
  CHECK_THROWS_WITH(short_storage.tensor(*short_storage.root().find("t"), "t"),
                    Catch::Contains("storage data/0 has 12 bytes, expected 4 elements"));
  const std::string good = read_file(kWeights);
  CHECK_THROWS_AS(TorchArchiveReader(good.substr(0, good.size() / 2), "cut.pt"), DataError);
  CHECK_THROWS_WITH(TorchArchiveReader("not a zip", "junk.pt"), Catch::Contains("junk.pt: not a PyTorch zip checkpoint"));
  ZipWriter no_pickle;
  no_pickle.add("a/version", "3\n");
  CHECK_THROWS_WITH(TorchArchiveReader(no_pickle.finish(), "empty.pt"), Catch::Contains("no <archive>/data.pkl"));
}
