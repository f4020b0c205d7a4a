#include <cmath>

#include "core/base/json.h"
#include "tests/testing/testing.h"

namespace nrlab {
namespace {

TEST(Json, RoundTripsValues) {
  Json j = Json::object();
  j.set("name", "cornell \"box\"\n");
  j.set("spp", 64);
  j.set("time", 1.25);
  j.set("ok", true);
  j.set("none", nullptr);
  Json arr = Json::array();
  arr.push_back(1);
  arr.push_back(2);
  arr.push_back(3.5);
  j.set("values", arr);
  for (int indent : {-1, 2}) {
    Json back = Json::parse(j.dump(indent));
    EXPECT_EQ(back.at("name").as_string(), "cornell \"box\"\n");
    EXPECT_EQ(back.at("spp").as_int(), 64);
    EXPECT_DOUBLE_EQ(back.at("time").as_number(), 1.25);
    EXPECT_TRUE(back.at("ok").as_bool());
    EXPECT_TRUE(back.at("none").is_null());
    EXPECT_EQ(back.at("values").size(), 3u);
    EXPECT_EQ(back.dump(), j.dump());
  }
  EXPECT_EQ(Json(0.1).dump(), "0.1");
  EXPECT_EQ(Json(1e300).dump(), "1e+300");
  EXPECT_EQ(Json(std::nan("")).dump(), "null");
  EXPECT_EQ(Json::parse("\"\\u00e9\\ud83d\\ude00\"").as_string(), "\xc3\xa9\xf0\x9f\x98\x80");
}

TEST(Json, ErrorsNameLineAndColumn) {
  NR_EXPECT_THROW_MSG(Json::parse("{\n  \"a\": 1,\n  \"b\": tru\n}", "t.json"), InputError,
                      "t.json:3:8: invalid JSON: invalid literal");
  NR_EXPECT_THROW_MSG(Json::parse("[1, 2", "t.json"), InputError, "expected ',' or ']'");
  NR_EXPECT_THROW_MSG(Json::parse("{\"a\": 1, \"a\": 2}", "t.json"), InputError,
                      "duplicate key 'a'");
  NR_EXPECT_THROW_MSG(Json::parse("1 2", "t.json"), InputError, "unexpected characters");
  Json j = Json::parse("{\n \"frames\": [\n  {\"m\": \"x\"}\n ]\n}", "f.json");
  NR_EXPECT_THROW_MSG(j.at("frames").at(0).at("m").as_number(), InputError,
                      "f.json:3:9: expected a number");
  NR_EXPECT_THROW_MSG(j.at("missing"), InputError, "f.json:1:1: missing key 'missing'");
}

}  // namespace
}  // namespace nrlab
