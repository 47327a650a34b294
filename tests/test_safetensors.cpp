// safetensors reader: round trip through the writer, the half-precision conversions, and one
// clean, located error for each kind of malformed file (truncation at every offset, header length
// bounds, dtype, offsets, JSON syntax, fields), plus a seeded corruption fuzz loop that must never
// crash (CI runs it under AddressSanitizer and UBSan).
#include <catch2/catch.hpp>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "phasesync/io/safetensors.hpp"
#include "support/test_files.hpp"

using namespace phasesync;

namespace {

const char* const kLabel = "policy.safetensors";

// 8-byte little-endian length + header + buffer, with the header length given explicitly.
std::string image(const std::string& header, const std::string& buffer, std::uint64_t n) {
  std::string out;
  for (int b = 0; b < 8; ++b) out += char((n >> (8 * b)) & 0xff);
  return out + header + buffer;
}
std::string image(const std::string& header, const std::string& buffer) {
  return image(header, buffer, header.size());
}

// A valid two-tensor file (F32 [2, 3] then F64 [2]).
std::string valid_image() {
  std::vector<TensorToSave> t = {{"w", {2, 3}, {1, 2, 3, 4, 5, 6}, TensorDType::F32},
                                 {"b", {2}, {-0.5, 0.25}, TensorDType::F64}};
  std::string bytes, error;
  REQUIRE(safetensors_bytes(t, {{"format", "pt"}}, bytes, &error));
  return bytes;
}

// Parses and returns the error ("" on success).
std::string parse_error(const std::string& bytes) {
  SafetensorsFile f;
  std::string error;
  if (f.parse(bytes, kLabel, &error)) return "";
  return error;
}

std::string header_error(const std::string& header, const std::string& buffer = "") {
  return parse_error(image(header, buffer));
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace

TEST_CASE("safetensors: writer and reader round trip, float and double", "[safetensors]") {
  const std::string path = phasesync_test::temp_dir() + "/roundtrip.safetensors";
  std::vector<TensorToSave> t = {{"layer.weight", {2, 3}, {1.5, -2, 3.25, 4, 5, 6.125}},
                                 {"layer.bias", {3}, {0.1, 0.2, 0.3}, TensorDType::F64},
                                 {"scalar", {}, {42}},
                                 {"empty", {0, 4}, {}}};
  std::string error;
  REQUIRE(save_safetensors(path, t, &error, {{"note", "quote \" and \\ and \n"}}));

  SafetensorsFile f;
  REQUIRE(f.load(path, &error));
  CHECK(f.path() == path);
  REQUIRE(f.tensors().size() == 4);
  REQUIRE(f.metadata().size() == 1);
  CHECK(f.metadata()[0].second == "quote \" and \\ and \n");

  const TensorInfo* w = f.find("layer.weight");
  REQUIRE(w != nullptr);
  CHECK(w->dtype == TensorDType::F32);
  CHECK(w->shape == std::vector<std::int64_t>{2, 3});
  CHECK(f.find("missing") == nullptr);

  std::vector<float> wf;
  REQUIRE(f.read_tensor("layer.weight", {2, 3}, wf, &error));
  CHECK(wf == std::vector<float>{1.5f, -2.f, 3.25f, 4.f, 5.f, 6.125f});
  std::vector<double> bd;
  REQUIRE(f.read_tensor("layer.bias", {-1}, bd, &error));
  CHECK(bd == std::vector<double>{0.1, 0.2, 0.3});  // F64 keeps every bit
  std::vector<float> bf;
  REQUIRE(f.read_tensor("layer.bias", bf, &error));
  CHECK(bf[0] == 0.1f);
  std::vector<double> s;
  REQUIRE(f.read_tensor("scalar", {}, s, &error));
  CHECK(s == std::vector<double>{42});
  std::vector<double> e;
  REQUIRE(f.read_tensor("empty", {0, 4}, e, &error));
  CHECK(e.empty());

  CHECK_FALSE(f.read_tensor("layer.weight", {3, 2}, wf, &error));
  CHECK(error == path + ": tensor 'layer.weight': shape [2, 3], expected [3, 2]");
  CHECK_FALSE(f.read_tensor("nope", wf, &error));
  CHECK(error == path + ": tensor 'nope': not found");
}

TEST_CASE("safetensors: F16 and BF16 are converted", "[safetensors]") {
  // F16: 1.0, -2.0, 65504 (max), 2^-24 (smallest subnormal), -0.0, 0.333 (0x3555)
  const std::uint16_t half[] = {0x3c00, 0xc000, 0x7bff, 0x0001, 0x8000, 0x3555};
  // BF16: 1.0, -3.0, 0.5
  const std::uint16_t bf[] = {0x3f80, 0xc040, 0x3f00};
  std::string buffer;
  for (std::uint16_t h : half) buffer += char(h & 0xff), buffer += char(h >> 8);
  for (std::uint16_t h : bf) buffer += char(h & 0xff), buffer += char(h >> 8);
  const std::string header = R"({"h":{"dtype":"F16","shape":[6],"data_offsets":[0,12]},)"
                             R"("g":{"dtype":"BF16","shape":[3],"data_offsets":[12,18]}})";
  SafetensorsFile f;
  std::string error;
  REQUIRE(f.parse(image(header, buffer), kLabel, &error));
  std::vector<double> h, g;
  REQUIRE(f.read_tensor("h", h, &error));
  REQUIRE(f.read_tensor("g", g, &error));
  CHECK(h[0] == 1.0);
  CHECK(h[1] == -2.0);
  CHECK(h[2] == 65504.0);
  CHECK(h[3] == std::ldexp(1.0, -24));
  CHECK(h[4] == 0.0);
  CHECK(std::signbit(h[4]));
  CHECK(h[5] == Approx(0.33325195).epsilon(1e-7));
  CHECK(g == std::vector<double>{1.0, -3.0, 0.5});
}

TEST_CASE("safetensors: header padding with spaces is accepted", "[safetensors]") {
  const std::string header = R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}}   )";
  CHECK(header_error(header, std::string(4, '\0')).empty());
  CHECK(header_error("{}\n\t ", "").empty());  // no tensors, empty buffer
}

TEST_CASE("safetensors: a file truncated at any offset fails cleanly", "[safetensors]") {
  const std::string full = valid_image();
  for (std::size_t cut = 0; cut < full.size(); ++cut) {
    INFO("cut at " << cut);
    const std::string error = parse_error(full.substr(0, cut));
    REQUIRE_FALSE(error.empty());
    CHECK(error.rfind(std::string(kLabel) + ": ", 0) == 0);
  }
  CHECK(parse_error(full.substr(0, 5)) == std::string(kLabel) +
                                              ": file is 5 bytes, too short for the 8-byte "
                                              "header length");
  // The same through the file system names the file.
  const std::string path =
      phasesync_test::write_temp_file("truncated.safetensors", full.substr(0, full.size() - 3));
  SafetensorsFile f;
  std::string error;
  CHECK_FALSE(f.load(path, &error));
  CHECK(error.rfind(path + ": ", 0) == 0);
  CHECK(contains(error, "data buffer holds"));
  CHECK(f.tensors().empty());

  CHECK_FALSE(f.load(phasesync_test::temp_dir() + "/does_not_exist.safetensors", &error));
  CHECK(contains(error, "does_not_exist.safetensors: cannot open file"));
}

TEST_CASE("safetensors: header length bounds", "[safetensors]") {
  const std::string header = R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})";
  const std::string buffer(4, '\0');
  CHECK(parse_error(image(header, buffer, 200'000'000)) ==
        std::string(kLabel) + ": header length 200000000 exceeds the limit of 100000000 bytes");
  CHECK(parse_error(image(header, buffer, ~std::uint64_t(0))) ==
        std::string(kLabel) +
            ": header length 18446744073709551615 exceeds the limit of 100000000 bytes");
  const std::string e = parse_error(image(header, buffer, header.size() + 5));
  CHECK(e == std::string(kLabel) + ": header length " + std::to_string(header.size() + 5) +
                 " runs past the end of the file (" + std::to_string(8 + header.size() + 4) +
                 " bytes)");
  // A header length that is too short cuts the JSON.
  CHECK(contains(parse_error(image(header, buffer, header.size() - 1)), "header JSON: byte"));
}

TEST_CASE("safetensors: dtype, shape and offsets are checked per tensor", "[safetensors]") {
  const std::string b8(8, '\0');
  SECTION("unsupported dtype") {
    CHECK(header_error(R"({"n":{"dtype":"I64","shape":[1],"data_offsets":[0,8]}})", b8) ==
          "policy.safetensors: tensor 'n': field 'dtype': 'I64' is not supported (supported: "
          "F32, F64, F16, BF16)");
    CHECK(contains(header_error(R"({"n":{"dtype":7,"shape":[1],"data_offsets":[0,8]}})", b8),
                   "tensor 'n': field 'dtype': must be a string, found a number"));
  }
  SECTION("size mismatch names file, tensor, offsets, shape and bytes") {
    CHECK(header_error(
              R"({"actor.0.weight":{"dtype":"F32","shape":[512,70],"data_offsets":[0,100]}})",
              std::string(100, '\0')) ==
          "policy.safetensors: tensor 'actor.0.weight': data_offsets [0, 100] do not match "
          "shape [512, 70] of F32 (143360 bytes)");
    CHECK(contains(header_error(R"({"n":{"dtype":"F32","shape":[2],"data_offsets":[8,0]}})", b8),
                   "data_offsets [8, 0] do not match shape [2] of F32 (8 bytes)"));
  }
  SECTION("overlap") {
    const std::string e = header_error(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
                                       R"("b":{"dtype":"F32","shape":[2],"data_offsets":[4,12]}})",
                                       std::string(12, '\0'));
    CHECK(e ==
          "policy.safetensors: tensor 'b': data_offsets [4, 12] overlap tensor 'a' (ends "
          "at 8)");
  }
  SECTION("gap, at the start and between tensors") {
    CHECK(header_error(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})", b8) ==
          "policy.safetensors: tensor 'a': data_offsets [4, 8] leave a gap after the start of "
          "the buffer (offset 0)");
    CHECK(contains(header_error(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},)"
                                R"("b":{"dtype":"F32","shape":[1],"data_offsets":[8,12]}})",
                                std::string(12, '\0')),
                   "tensor 'b': data_offsets [8, 12] leave a gap after tensor 'a' (ends at 4)"));
  }
  SECTION("tensors must end exactly at the end of the buffer") {
    CHECK(header_error(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})", b8) ==
          "policy.safetensors: tensors cover 4 bytes but the data buffer holds 8 bytes (file "
          "size 70 - 8 - header length 54)");
  }
  SECTION("offsets out of order in the header are fine when they tile") {
    CHECK(header_error(R"({"b":{"dtype":"F32","shape":[1],"data_offsets":[4,8]},)"
                       R"("a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})",
                       b8)
              .empty());
  }
  SECTION("shape elements") {
    CHECK(header_error(R"({"n":{"dtype":"F32","shape":[2.5],"data_offsets":[0,8]}})", b8) ==
          "policy.safetensors: tensor 'n': field 'shape': element 0 is not a non-negative "
          "integer: 2.5");
    CHECK(contains(header_error(R"({"n":{"dtype":"F32","shape":[2,-1],"data_offsets":[0,8]}})", b8),
                   "field 'shape': element 1 is not a non-negative integer: -1"));
    CHECK(contains(header_error(R"({"n":{"dtype":"F32","shape":["2"],"data_offsets":[0,8]}})", b8),
                   "field 'shape': element 0 is not a non-negative integer (a string)"));
    CHECK(contains(header_error(R"({"n":{"dtype":"F32","shape":2,"data_offsets":[0,8]}})", b8),
                   "field 'shape': must be an array, found a number"));
    CHECK(contains(header_error(R"({"n":{"dtype":"F32","shape":[1e1],"data_offsets":[0,8]}})", b8),
                   "element 0 is not a non-negative integer: 1e1"));
    CHECK(contains(header_error(R"({"n":{"dtype":"F32","shape":[99999999999999999999],)"
                                R"("data_offsets":[0,8]}})",
                                b8),
                   "element 0 is not a non-negative integer: 99999999999999999999"));
    CHECK(contains(header_error(R"({"n":{"dtype":"F64","shape":[4294967296,4294967296,2],)"
                                R"("data_offsets":[0,8]}})",
                                b8),
                   "element count overflows 64 bits"));
    CHECK(contains(header_error(R"({"n":{"dtype":"F64","shape":[4294967296,1073741824],)"
                                R"("data_offsets":[0,8]}})",
                                b8),
                   "byte size overflows 64 bits"));
  }
  SECTION("missing and unexpected fields") {
    CHECK(header_error(R"({"n":{"dtype":"F32","data_offsets":[0,8]}})", b8) ==
          "policy.safetensors: tensor 'n': field 'shape': missing");
    CHECK(contains(header_error(R"({"n":{"shape":[2],"data_offsets":[0,8]}})", b8),
                   "tensor 'n': field 'dtype': missing"));
    CHECK(contains(header_error(R"({"n":{"dtype":"F32","shape":[2]}})", b8),
                   "tensor 'n': field 'data_offsets': missing"));
    CHECK(contains(header_error(R"({"n":{"dtype":"F32","shape":[2],"data_offsets":[0,8],)"
                                R"("extra":1}})",
                                b8),
                   "tensor 'n': unexpected field 'extra'"));
    CHECK(contains(header_error(R"({"n":{"dtype":"F32","shape":[2],"data_offsets":[0]}})", b8),
                   "field 'data_offsets': must be an array of two non-negative integers"));
    CHECK(contains(header_error(R"({"n":[1,2]})", b8),
                   "tensor 'n': must be an object, found an array"));
  }
  SECTION("metadata must map strings to strings") {
    CHECK(contains(header_error(R"({"__metadata__":{"k":1}})"),
                   "field '__metadata__.k': must be a string, found a number"));
    CHECK(contains(header_error(R"({"__metadata__":"x"})"),
                   "field '__metadata__': must be an object of strings, found a string"));
  }
}

TEST_CASE("safetensors: malformed JSON headers are rejected with a position", "[safetensors]") {
  struct Case {
    const char* header;
    const char* reason;
  };
  const Case cases[] = {
      {"", "byte 0: expected a value, found end of text"},
      {"{", "byte 1: expected an object key, found end of text"},
      {"[]", "header JSON: must be an object, found an array"},
      {R"({"a":{}} x)", "byte 9: unexpected 'x' after the end of the JSON value"},
      {R"({"a":{},})", "byte 8: expected an object key in double quotes, found '}'"},
      {R"({"a" {}})", "byte 5: expected ':', found '{'"},
      {R"({'a':{}})", "expected an object key in double quotes, found '''"},
      {R"({"a":tru})", "unsupported JSON value starting with 't'"},
      {R"({"a":null})", "unsupported JSON value starting with 'n'"},
      {R"({"a":NaN})", "unsupported JSON value starting with 'N'"},
      {R"({"a":01})", "leading zero in number"},
      {R"({"a":1.})", "expected a digit after the decimal point"},
      {R"({"a":-})", "expected a digit in number"},
      {R"({"a":"x\qy"})", "invalid escape '\\q' in string"},
      {R"({"a":"\u12G4"})", "invalid hex digit 'G' in \\u escape"},
      {R"({"a":"\ud800"})", "high surrogate not followed by a \\u low surrogate"},
      {R"({"a":"\udc00"})", "unpaired low surrogate"},
      {"{\"a\":\"x\ty\"}", "control character \\x09 inside a string"},
      {R"({"a":"unterminated)", "unterminated string"},
      {R"({"a":[1,2)", "expected ']', found end of text"},
      {R"({"a":[1 2]})", "expected ']', found '2'"},
      {R"({"w":{},"w":{}})", "byte 8: duplicate key 'w'"},
      {R"({"a":[[[[[[[[1]]]]]]]]})", "nesting deeper than 8 levels"},
  };
  for (const Case& c : cases) {
    INFO("header: " << c.header);
    const std::string e = header_error(c.header);
    CHECK(e.rfind("policy.safetensors: header JSON: ", 0) == 0);
    CHECK(contains(e, c.reason));
  }
  // Depth 8 itself is fine (the error then comes from the tensor entry, not the parser).
  CHECK(contains(header_error(R"({"a":[[[[[[[1]]]]]]]})"), "tensor 'a': must be an object"));
}

TEST_CASE("safetensors: JSON strings decode escapes and surrogate pairs", "[safetensors]") {
  detail::JsonValue v;
  std::string error;
  REQUIRE(detail::parse_json(R"({"k":"a\"b\\c\/d\b\f\n\r\t\u00e9\ud83d\ude00"})", v, error));
  CHECK(v.get("k")->text == "a\"b\\c/d\b\f\n\r\t\xc3\xa9\xf0\x9f\x98\x80");
  REQUIRE(detail::parse_json(R"([0, -1.5e-3, 12])", v, error));
  double x = 0;
  REQUIRE(v.items[1].as_real(x));
  CHECK(x == -1.5e-3);
  std::uint64_t n = 0;
  CHECK(v.items[2].as_uint64(n));
  CHECK(n == 12);
  CHECK_FALSE(v.items[1].as_uint64(n));
}

TEST_CASE("safetensors: seeded random corruption never crashes", "[safetensors]") {
  const std::string base = valid_image();
  std::mt19937_64 rng(20240607);
  auto pick = [&](std::size_t n) { return std::size_t(rng() % (n == 0 ? 1 : n)); };
  int accepted = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    std::string bytes = base;
    const int edits = 1 + int(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      switch (rng() % 7) {
        case 0:  // flip a byte
          bytes[pick(bytes.size())] ^= char(1 + rng() % 255);
          break;
        case 1:  // set a header byte to a JSON-significant character
          if (bytes.size() > 8) {
            const char chars[] = "{}[]\",:0123456789-.eE\\u ";
            bytes[8 + pick(bytes.size() - 8)] = chars[pick(sizeof chars - 1)];
          }
          break;
        case 2:  // truncate
          bytes.resize(pick(bytes.size() + 1));
          break;
        case 3:  // insert a byte
          bytes.insert(bytes.begin() + std::ptrdiff_t(pick(bytes.size() + 1)), char(rng()));
          break;
        case 4:  // delete a byte
          if (!bytes.empty()) bytes.erase(bytes.begin() + std::ptrdiff_t(pick(bytes.size())));
          break;
        case 5:  // rewrite the header length
          if (bytes.size() >= 8) {
            const std::uint64_t n = rng() % 4 == 0 ? rng() : rng() % (bytes.size() + 16);
            for (int b = 0; b < 8; ++b) bytes[std::size_t(b)] = char((n >> (8 * b)) & 0xff);
          }
          break;
        default:  // append garbage
          bytes += std::string(pick(16), char(rng()));
          break;
      }
    }
    SafetensorsFile f;
    std::string error;
    if (f.parse(bytes, kLabel, &error)) {
      ++accepted;
      for (const TensorInfo& t : f.tensors()) {
        std::vector<double> v;
        REQUIRE(f.read_tensor(t.name, v, &error));
        REQUIRE(v.size() == t.numel);
      }
    } else {
      REQUIRE(error.rfind(std::string(kLabel) + ": ", 0) == 0);
      REQUIRE(f.tensors().empty());
    }
  }
  INFO("accepted " << accepted << " of 20000 mutated files");
  CHECK(accepted < 20000);
}
