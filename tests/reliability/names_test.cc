// Names that become file names or JSON strings of the outputs: path-like, control,
// over-long and non-UTF-8 names are refused with the reason, valid UTF-8 is accepted.

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "adapters/prediction.h"
#include "io/dataset_json.h"
#include "io/io_test_util.h"

namespace ssme {
namespace {

TEST_CASE("UnsafeFileNameReason accepts UTF-8 names and refuses path-like or broken ones") {
  CHECK(UnsafeFileNameReason("FlowFace-like") == "");
  CHECK(UnsafeFileNameReason("<img src=x onerror=alert(1)>") == "");  // escaped by the reports
  CHECK(UnsafeFileNameReason("caf\xc3\xa9") == "");                   // U+00E9
  CHECK(UnsafeFileNameReason("\xe6\x97\xa5\xe6\x9c\xac") == "");      // U+65E5 U+672C
  CHECK(UnsafeFileNameReason("\xf0\x9f\x98\x80") == "");              // U+1F600
  CHECK(UnsafeFileNameReason(std::string(128, 'a')) == "");

  CHECK(UnsafeFileNameReason("") == "it is empty");
  CHECK(UnsafeFileNameReason(std::string(129, 'a')) == "it is 129 bytes long, more than 128");
  CHECK(UnsafeFileNameReason("../../x") == "it contains a path separator");
  CHECK(UnsafeFileNameReason("a\\b") == "it contains a path separator");
  CHECK(UnsafeFileNameReason("..") == "it is a relative directory");
  CHECK(UnsafeFileNameReason(".hidden") == "it starts with '.'");
  CHECK(UnsafeFileNameReason("a\nb") == "it contains a control character");
  const std::string not_utf8 = "it is not valid UTF-8";
  CHECK(UnsafeFileNameReason("method\xff") == not_utf8);        // not a lead byte
  CHECK(UnsafeFileNameReason("\x80x") == not_utf8);             // lone continuation byte
  CHECK(UnsafeFileNameReason("x\xe6\x97") == not_utf8);         // truncated sequence
  CHECK(UnsafeFileNameReason("seq\xc3\x28") == not_utf8);       // bad continuation
  CHECK(UnsafeFileNameReason("\xc0\xaf") == not_utf8);          // overlong '/'
  CHECK(UnsafeFileNameReason("\xe0\x80\xaf") == not_utf8);      // overlong '/', 3 bytes
  CHECK(UnsafeFileNameReason("\xed\xa0\x80") == not_utf8);      // UTF-16 surrogate U+D800
  CHECK(UnsafeFileNameReason("\xf4\x90\x80\x80") == not_utf8);  // U+110000
}

TEST_CASE("method folders whose names cannot name result files are refused") {
  testing::TempDir dir;
  auto make_method = [&](const std::string& folder) {
    const std::filesystem::path path = std::filesystem::path(dir.File(folder));
    std::filesystem::create_directories(path);
    std::ofstream(path / "method.json")
        << R"({"name": "m", "adapter": "perspective", "topology": "synthetic_flame_like",
               "category": "sequence"})";
    return path.string();
  };
  const std::vector<MethodEntry> ok = LoadMethod(make_method("good_method"));
  REQUIRE(ok.size() == 1);
  CHECK(ok[0].method.id == "good_method");
  CHECK_INPUT_ERROR(LoadMethod(make_method("method\xff")),
                    "the method folder name cannot be used as a file name (it is not valid UTF-8)");
  CHECK_INPUT_ERROR(LoadMethod(make_method(std::string(200, 'm'))), "200 bytes long");
}

}  // namespace
}  // namespace ssme
