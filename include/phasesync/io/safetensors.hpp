// A strict reader and a small writer for the safetensors format (https://github.com/huggingface/
// safetensors), used to ship the deployable recurrent actor (io/recurrent_actor.hpp,
// docs/policy-format.md).
//
// File layout: an 8-byte little-endian unsigned header length N, then N bytes of a UTF-8 JSON
// object, then the byte buffer. Each key of the object except "__metadata__" names a tensor:
//   "name": {"dtype": "F32", "shape": [rows, cols], "data_offsets": [begin, end]}
// with offsets relative to the start of the byte buffer; "__metadata__" is a string->string map.
//
// Not real-time: loading reads the whole file into memory and allocates. It builds with
// -fno-exceptions -fno-rtti: no throw, no try, no typeid; numbers go through std::from_chars. Every
// check that can fail reports "<file>: <where>: <reason>" through the `error` out-parameter and
// returns false; a malformed file never crashes, hangs or allocates without bound
// (tests/test_safetensors.cpp holds the regression cases, tests/fuzz/ the libFuzzer harnesses,
// docs/fuzzing.md). Checks, in order, against SafetensorsLimits (defaults in brackets):
//   - the path is a regular file (not a directory or device) of at most max_file_bytes [1 GiB];
//   - the header length N is at most max_header_bytes [100 MB] and 8 + N <= file size;
//   - the header is one JSON object: strings with escapes, numbers, arrays and objects only,
//     nesting depth at most kJsonMaxDepth, no duplicate keys, nothing but whitespace after it;
//     its members are parsed one at a time (no document tree of the whole header), and no array or
//     object inside holds more than max_container_items [4096] entries, so the parser's memory is
//     a small multiple of N (at most ~8 N, tested; the tensor table itself is ~3-5 N);
//   - per tensor: exactly the fields dtype, shape and data_offsets; dtype one of F32, F64, F16,
//     BF16; at most max_dims [32] extents, each at most max_extent [2^24], the element count at
//     most max_elements [2^29] (products overflow-checked; a zero extent does not excuse a huge
//     one: [0, 2^63-1] is refused); data_offsets two integers with end - begin == numel * size;
//   - all tensors together cover the byte buffer exactly: sorted by offset they start at 0, follow
//     each other without gap or overlap, and the last one ends at file size - 8 - N.
#pragma once

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <set>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "phasesync/io/detail/input_file.hpp"
#include "phasesync/io/detail/json.hpp"

namespace phasesync {

inline constexpr std::uint64_t kSafetensorsMaxFileBytes = std::uint64_t(1) << 30;  // 1 GiB
// The reference implementation's header limit.
inline constexpr std::uint64_t kSafetensorsMaxHeaderBytes = 100'000'000;  // 100 MB

// What the reader accepts from an untrusted file (see the header comment). The defaults admit any
// network this project ships or trains with a wide margin (the paper's actor: 100 k elements, its
// largest extent 768); tighten them for a small target, loosen them for a larger model.
struct SafetensorsLimits {
  std::uint64_t max_file_bytes = kSafetensorsMaxFileBytes;
  std::uint64_t max_header_bytes = kSafetensorsMaxHeaderBytes;
  std::uint64_t max_dims = 32;                          // numpy's NPY_MAXDIMS
  std::uint64_t max_extent = std::uint64_t(1) << 24;    // per shape entry (16.8 M)
  std::uint64_t max_elements = std::uint64_t(1) << 29;  // per tensor (1 GiB of F16)
  std::uint64_t max_container_items = 4096;  // entries of one JSON array or object below the root
};

namespace detail {

inline bool safetensors_fail(std::string* error, std::string message) {
  if (error != nullptr) *error = one_line(std::move(message));
  return false;
}

inline std::uint64_t read_le_u64(const unsigned char* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

inline float half_to_float(std::uint16_t h) {
  const std::uint32_t sign = std::uint32_t(h & 0x8000u) << 16;
  std::uint32_t exp = (h >> 10) & 0x1fu;
  std::uint32_t mant = h & 0x3ffu;
  std::uint32_t bits;
  if (exp == 0x1f) {
    bits = sign | 0x7f800000u | (mant << 13);  // Inf / NaN
  } else if (exp != 0) {
    bits = sign | ((exp + 112u) << 23) | (mant << 13);  // normal: rebias 15 -> 127
  } else if (mant == 0) {
    bits = sign;  // +-0
  } else {
    // Subnormal half: shift the mantissa up until its leading one reaches the implicit bit.
    exp = 113;
    while ((mant & 0x400u) == 0) {
      mant <<= 1;
      --exp;
    }
    bits = sign | (exp << 23) | ((mant & 0x3ffu) << 13);
  }
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

}  // namespace detail

// ------------------------------------------------------------------------------------------------
enum class TensorDType : int { F32 = 0, F64 = 1, F16 = 2, BF16 = 3 };

constexpr const char* to_string(TensorDType d) noexcept {
  switch (d) {
    case TensorDType::F32:
      return "F32";
    case TensorDType::F64:
      return "F64";
    case TensorDType::F16:
      return "F16";
    case TensorDType::BF16:
      return "BF16";
  }
  return "?";
}

constexpr std::uint64_t dtype_size(TensorDType d) noexcept {
  return d == TensorDType::F64 ? 8 : (d == TensorDType::F32 ? 4 : 2);
}

struct TensorInfo {
  std::string name;
  TensorDType dtype = TensorDType::F32;
  std::vector<std::int64_t> shape;
  std::uint64_t numel = 1;
  std::uint64_t begin = 0;  // byte offsets into the data buffer
  std::uint64_t end = 0;
};

inline std::string shape_to_string(const std::vector<std::int64_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) s += ", ";
    s += shape[i] < 0 ? std::string("*") : std::to_string(shape[i]);
  }
  return s + "]";
}

class SafetensorsFile {
 public:
  // Reads and validates a whole file. On failure the object is left empty.
  bool load(const std::string& path, std::string* error, const SafetensorsLimits& limits = {}) {
    clear();
    std::uint64_t size = 0;
    std::string reason;
    if (!detail::check_input_file(path, limits.max_file_bytes, size, reason)) {
      return detail::safetensors_fail(error, path + ": " + reason);
    }
    std::ifstream in(path, std::ios::binary);
    if (!in.is_open()) return detail::safetensors_fail(error, path + ": cannot open file");
    std::string bytes(static_cast<std::size_t>(size), '\0');
    if (size > 0 && !in.read(bytes.data(), static_cast<std::streamsize>(size))) {
      return detail::safetensors_fail(error, path + ": read failed (file shorter than its size?)");
    }
    return parse(std::move(bytes), path, error, limits);
  }

  // Validates an in-memory file image; `label` names it in error messages.
  bool parse(std::string bytes, const std::string& label, std::string* error,
             const SafetensorsLimits& limits = {}) {
    clear();
    if (!parse_impl(bytes, label, error, limits)) {
      clear();
      return false;
    }
    bytes_ = std::move(bytes);
    path_ = label;
    return true;
  }

  void clear() {
    path_.clear();
    bytes_.clear();
    tensors_.clear();
    metadata_.clear();
    data_start_ = 0;
  }

  const std::string& path() const { return path_; }
  // Tensors in header order.
  const std::vector<TensorInfo>& tensors() const { return tensors_; }
  const std::vector<std::pair<std::string, std::string>>& metadata() const { return metadata_; }

  const TensorInfo* find(std::string_view name) const {
    for (const TensorInfo& t : tensors_) {
      if (t.name == name) return &t;
    }
    return nullptr;
  }

  // Converts a tensor to S (float or double), row-major, after checking its shape against
  // `expected_shape`; an entry of -1 matches any extent. The overload without a shape accepts any.
  template <typename S>
  bool read_tensor(std::string_view name, const std::vector<std::int64_t>& expected_shape,
                   std::vector<S>& out, std::string* error) const {
    const TensorInfo* t = find(name);
    if (t == nullptr) {
      return detail::safetensors_fail(error,
                                      path_ + ": tensor '" + std::string(name) + "': not found");
    }
    bool match = t->shape.size() == expected_shape.size();
    for (std::size_t i = 0; match && i < expected_shape.size(); ++i) {
      match = expected_shape[i] < 0 || expected_shape[i] == t->shape[i];
    }
    if (!match) {
      return detail::safetensors_fail(error, path_ + ": tensor '" + t->name + "': shape " +
                                                 shape_to_string(t->shape) + ", expected " +
                                                 shape_to_string(expected_shape));
    }
    convert(*t, out);
    return true;
  }

  // Converts a tensor of any shape.
  template <typename S>
  bool read_tensor(std::string_view name, std::vector<S>& out, std::string* error) const {
    const TensorInfo* t = find(name);
    if (t == nullptr) {
      return detail::safetensors_fail(error,
                                      path_ + ": tensor '" + std::string(name) + "': not found");
    }
    convert(*t, out);
    return true;
  }

  // Element i (row-major) of a tensor of this file, converted to S; i < t.numel. For loaders that
  // fill their own storage without an intermediate copy of the whole tensor.
  template <typename S>
  S element(const TensorInfo& t, std::uint64_t i) const {
    const auto* p = reinterpret_cast<const unsigned char*>(bytes_.data()) + data_start_ + t.begin;
    const std::size_t k = static_cast<std::size_t>(i);
    switch (t.dtype) {
      case TensorDType::F32: {
        std::uint32_t bits = 0;
        for (int b = 3; b >= 0; --b) bits = (bits << 8) | p[4 * k + std::size_t(b)];
        float f;
        std::memcpy(&f, &bits, sizeof f);
        return static_cast<S>(f);
      }
      case TensorDType::F64: {
        const std::uint64_t bits = detail::read_le_u64(p + 8 * k);
        double d;
        std::memcpy(&d, &bits, sizeof d);
        return static_cast<S>(d);
      }
      case TensorDType::F16:
        return static_cast<S>(
            detail::half_to_float(std::uint16_t(p[2 * k] | (std::uint16_t(p[2 * k + 1]) << 8))));
      case TensorDType::BF16: {
        const std::uint32_t bits =
            (std::uint32_t(p[2 * k]) << 16) | (std::uint32_t(p[2 * k + 1]) << 24);
        float f;
        std::memcpy(&f, &bits, sizeof f);
        return static_cast<S>(f);
      }
    }
    return S(0);
  }

 private:
  template <typename S>
  void convert(const TensorInfo& t, std::vector<S>& out) const {
    out.resize(static_cast<std::size_t>(t.numel));
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = element<S>(t, i);
  }

  static bool parse_dtype(std::string_view s, TensorDType& d) {
    if (s == "F32") {
      d = TensorDType::F32;
    } else if (s == "F64") {
      d = TensorDType::F64;
    } else if (s == "F16") {
      d = TensorDType::F16;
    } else if (s == "BF16") {
      d = TensorDType::BF16;
    } else {
      return false;
    }
    return true;
  }

  bool parse_tensor(const std::string& label, const std::string& name, const detail::JsonValue& v,
                    const SafetensorsLimits& limits, TensorInfo& t, std::string* error) {
    using detail::JsonValue;
    const std::string where = label + ": tensor '" + name + "'";
    auto fail = [&](const std::string& reason) {
      return detail::safetensors_fail(error, where + ": " + reason);
    };
    if (v.kind != JsonValue::Kind::Object) {
      return fail(std::string("must be an object, found ") + detail::json_kind_name(v.kind));
    }
    for (const std::string& key : v.keys) {
      if (key != "dtype" && key != "shape" && key != "data_offsets") {
        return fail("unexpected field '" + key + "' (allowed: dtype, shape, data_offsets)");
      }
    }
    t.name = name;
    const JsonValue* dtype = v.get("dtype");
    const JsonValue* shape = v.get("shape");
    const JsonValue* offsets = v.get("data_offsets");
    if (dtype == nullptr) return fail("field 'dtype': missing");
    if (shape == nullptr) return fail("field 'shape': missing");
    if (offsets == nullptr) return fail("field 'data_offsets': missing");
    if (dtype->kind != JsonValue::Kind::String) {
      return fail(std::string("field 'dtype': must be a string, found ") +
                  detail::json_kind_name(dtype->kind));
    }
    if (!parse_dtype(dtype->text, t.dtype)) {
      return fail("field 'dtype': '" + dtype->text.substr(0, 32) +
                  "' is not supported (supported: F32, F64, F16, BF16)");
    }
    if (shape->kind != JsonValue::Kind::Array) {
      return fail(std::string("field 'shape': must be an array, found ") +
                  detail::json_kind_name(shape->kind));
    }
    if (shape->items.size() > limits.max_dims) {
      return fail("field 'shape': " + std::to_string(shape->items.size()) +
                  " dimensions, more than the limit of " + std::to_string(limits.max_dims));
    }
    t.numel = 1;
    for (std::size_t i = 0; i < shape->items.size(); ++i) {
      std::uint64_t extent = 0;
      if (!shape->items[i].as_uint64(extent) ||
          extent > std::uint64_t(std::numeric_limits<std::int64_t>::max())) {
        const JsonValue& e = shape->items[i];
        return fail("field 'shape': element " + std::to_string(i) +
                    " is not a non-negative integer" +
                    (e.kind == JsonValue::Kind::Number
                         ? ": " + e.text
                         : std::string(" (") + detail::json_kind_name(e.kind) + ")"));
      }
      t.shape.push_back(std::int64_t(extent));
      if (extent != 0 && t.numel > std::numeric_limits<std::uint64_t>::max() / extent) {
        return fail("field 'shape': " + shape_to_string(t.shape) +
                    "...: element count overflows 64 bits");
      }
      t.numel *= extent;
    }
    const std::uint64_t elem = dtype_size(t.dtype);
    if (t.numel > std::numeric_limits<std::uint64_t>::max() / elem) {
      return fail("field 'shape': byte size overflows 64 bits");
    }
    // After the overflow checks (which name the more specific cause), the caps. A zero extent
    // would make any other extent "free", and loops over the rows or columns of an empty matrix
    // still run once per column: [0, 2^63-1] hung a loader before this check.
    for (std::size_t i = 0; i < t.shape.size(); ++i) {
      if (std::uint64_t(t.shape[i]) > limits.max_extent) {
        return fail("field 'shape': element " + std::to_string(i) + " is " +
                    std::to_string(t.shape[i]) + ", more than the limit of " +
                    std::to_string(limits.max_extent) + " per dimension");
      }
    }
    if (t.numel > limits.max_elements) {
      return fail("field 'shape': " + shape_to_string(t.shape) + " has " + std::to_string(t.numel) +
                  " elements, more than the limit of " + std::to_string(limits.max_elements));
    }
    if (offsets->kind != JsonValue::Kind::Array || offsets->items.size() != 2 ||
        !offsets->items[0].as_uint64(t.begin) || !offsets->items[1].as_uint64(t.end)) {
      return fail("field 'data_offsets': must be an array of two non-negative integers");
    }
    const std::uint64_t bytes = t.numel * elem;
    if (t.end < t.begin || t.end - t.begin != bytes) {
      return fail("data_offsets [" + std::to_string(t.begin) + ", " + std::to_string(t.end) +
                  "] do not match shape " + shape_to_string(t.shape) + " of " + to_string(t.dtype) +
                  " (" + std::to_string(bytes) + " bytes)");
    }
    return true;
  }

  // The header object, one member at a time: each member's tree is bounded by
  // limits.max_container_items and dropped once it is turned into a TensorInfo or metadata.
  bool parse_header(std::string_view header, const std::string& label,
                    const SafetensorsLimits& limits, std::string* error) {
    using detail::JsonValue;
    auto json_fail = [&](const std::string& why) {
      return detail::safetensors_fail(error, label + ": header JSON: " + why);
    };
    detail::JsonParser parser(header, static_cast<std::size_t>(limits.max_container_items));
    std::string why;
    {
      // A non-object top-level value gets the same message as before the streaming parser.
      std::size_t p = 0;
      while (p < header.size() &&
             (header[p] == ' ' || header[p] == '\t' || header[p] == '\n' || header[p] == '\r')) {
        ++p;
      }
      if (p >= header.size() || header[p] != '{') {
        JsonValue root;
        if (!detail::JsonParser(header, static_cast<std::size_t>(limits.max_container_items))
                 .parse(root, why)) {
          return json_fail(why);
        }
        return json_fail(std::string("must be an object, found ") +
                         detail::json_kind_name(root.kind));
      }
    }
    if (!parser.begin_object(why)) return json_fail(why);
    // JSON syntax errors come first wherever they are; the first error in a member's content is
    // kept (and nothing more is stored) until the whole text has parsed.
    std::string content_error;
    std::set<std::string> seen;  // ~80 bytes per key; a tensor entry is at least ~50 header bytes
    std::string key;
    JsonValue v;
    for (;;) {
      std::size_t key_offset = 0;
      bool done = false;
      if (!parser.next_member(key, key_offset, v, done, why)) return json_fail(why);
      if (done) break;
      if (!seen.insert(key).second) {
        return json_fail(detail::JsonParser::at(key_offset, "duplicate key '" + key + "'"));
      }
      if (content_error.empty()) member_content(label, key, v, limits, content_error);
    }
    if (!parser.finish(why)) return json_fail(why);
    if (!content_error.empty()) return detail::safetensors_fail(error, std::move(content_error));
    return true;
  }

  // One top-level member: the metadata map or a tensor entry. On failure `message` is set.
  void member_content(const std::string& label, const std::string& key, detail::JsonValue& v,
                      const SafetensorsLimits& limits, std::string& message) {
    using detail::JsonValue;
    if (key == "__metadata__") {
      if (v.kind != JsonValue::Kind::Object) {
        message = label + ": field '__metadata__': must be an object of strings, found " +
                  detail::json_kind_name(v.kind);
        return;
      }
      for (std::size_t j = 0; j < v.keys.size(); ++j) {
        if (v.items[j].kind != JsonValue::Kind::String) {
          message = label + ": field '__metadata__." + v.keys[j] + "': must be a string, found " +
                    detail::json_kind_name(v.items[j].kind);
          return;
        }
        metadata_.emplace_back(v.keys[j], std::move(v.items[j].text));
      }
      return;
    }
    TensorInfo t;
    if (!parse_tensor(label, key, v, limits, t, &message)) return;
    tensors_.push_back(std::move(t));
  }

  bool parse_impl(const std::string& bytes, const std::string& label, std::string* error,
                  const SafetensorsLimits& limits) {
    using detail::JsonValue;
    const std::uint64_t size = bytes.size();
    if (size > limits.max_file_bytes) {
      return detail::safetensors_fail(error, label + ": file is " + std::to_string(size) +
                                                 " bytes, more than the limit of " +
                                                 std::to_string(limits.max_file_bytes));
    }
    if (size < 8) {
      return detail::safetensors_fail(error, label + ": file is " + std::to_string(size) +
                                                 " bytes, too short for the 8-byte header length");
    }
    const std::uint64_t n =
        detail::read_le_u64(reinterpret_cast<const unsigned char*>(bytes.data()));
    if (n > limits.max_header_bytes) {
      return detail::safetensors_fail(
          error, label + ": header length " + std::to_string(n) + " exceeds the limit of " +
                     std::to_string(limits.max_header_bytes) + " bytes");
    }
    if (n > size - 8) {
      return detail::safetensors_fail(error, label + ": header length " + std::to_string(n) +
                                                 " runs past the end of the file (" +
                                                 std::to_string(size) + " bytes)");
    }
    if (!parse_header(std::string_view(bytes.data() + 8, static_cast<std::size_t>(n)), label,
                      limits, error)) {
      return false;
    }
    // The tensors must tile the byte buffer exactly.
    const std::uint64_t buffer = size - 8 - n;
    std::vector<const TensorInfo*> order;
    for (const TensorInfo& t : tensors_) order.push_back(&t);
    std::sort(order.begin(), order.end(), [](const TensorInfo* a, const TensorInfo* b) {
      return a->begin != b->begin ? a->begin < b->begin : a->end < b->end;
    });
    std::uint64_t cursor = 0;
    const TensorInfo* previous = nullptr;
    for (const TensorInfo* t : order) {
      if (t->begin != cursor) {
        const std::string range =
            "data_offsets [" + std::to_string(t->begin) + ", " + std::to_string(t->end) + "]";
        const std::string prev =
            previous == nullptr
                ? std::string("the start of the buffer (offset 0)")
                : "tensor '" + previous->name + "' (ends at " + std::to_string(cursor) + ")";
        return detail::safetensors_fail(
            error, label + ": tensor '" + t->name + "': " + range +
                       (t->begin < cursor ? " overlap " : " leave a gap after ") + prev);
      }
      cursor = t->end;
      previous = t;
    }
    if (cursor != buffer) {
      return detail::safetensors_fail(error, label + ": tensors cover " + std::to_string(cursor) +
                                                 " bytes but the data buffer holds " +
                                                 std::to_string(buffer) + " bytes (file size " +
                                                 std::to_string(size) + " - 8 - header length " +
                                                 std::to_string(n) + ")");
    }
    data_start_ = 8 + n;
    return true;
  }

  std::string path_;
  std::string bytes_;
  std::vector<TensorInfo> tensors_;
  std::vector<std::pair<std::string, std::string>> metadata_;
  std::uint64_t data_start_ = 0;
};

// ------------------------------------------------------------------------------------------------
// Writer (F32 or F64), for tests and tools. Values are given row-major in double and rounded to the
// tensor's dtype. The header is padded with spaces to a multiple of 8 bytes, as the reference
// implementation does.
struct TensorToSave {
  std::string name;
  std::vector<std::int64_t> shape;
  std::vector<double> values;
  TensorDType dtype = TensorDType::F32;
};

inline bool safetensors_bytes(const std::vector<TensorToSave>& tensors,
                              const std::vector<std::pair<std::string, std::string>>& metadata,
                              std::string& out, std::string* error) {
  std::string header = "{";
  bool first = true;
  if (!metadata.empty()) {
    header += "\"__metadata__\":{";
    for (std::size_t i = 0; i < metadata.size(); ++i) {
      if (i > 0) header += ',';
      detail::append_json_string(header, metadata[i].first);
      header += ':';
      detail::append_json_string(header, metadata[i].second);
    }
    header += '}';
    first = false;
  }
  std::uint64_t offset = 0;
  for (std::size_t i = 0; i < tensors.size(); ++i) {
    const TensorToSave& t = tensors[i];
    if (t.name.empty() || t.name == "__metadata__") {
      return detail::safetensors_fail(error, "tensor '" + t.name + "': invalid name");
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (tensors[j].name == t.name) {
        return detail::safetensors_fail(error, "tensor '" + t.name + "': given twice");
      }
    }
    if (t.dtype != TensorDType::F32 && t.dtype != TensorDType::F64) {
      return detail::safetensors_fail(error, "tensor '" + t.name +
                                                 "': the writer supports F32 "
                                                 "and F64 only");
    }
    std::uint64_t numel = 1;
    for (const std::int64_t e : t.shape) {
      if (e < 0) {
        return detail::safetensors_fail(error, "tensor '" + t.name + "': negative extent");
      }
      numel *= std::uint64_t(e);
    }
    if (numel != t.values.size()) {
      return detail::safetensors_fail(
          error, "tensor '" + t.name + "': shape " + shape_to_string(t.shape) + " needs " +
                     std::to_string(numel) + " values, given " + std::to_string(t.values.size()));
    }
    const std::uint64_t nbytes = numel * dtype_size(t.dtype);
    if (!first) header += ',';
    first = false;
    detail::append_json_string(header, t.name);
    header += ":{\"dtype\":\"";
    header += to_string(t.dtype);
    header += "\",\"shape\":[";
    for (std::size_t k = 0; k < t.shape.size(); ++k) {
      if (k > 0) header += ',';
      header += std::to_string(t.shape[k]);
    }
    header += "],\"data_offsets\":[" + std::to_string(offset) + "," +
              std::to_string(offset + nbytes) + "]}";
    offset += nbytes;
  }
  header += '}';
  while (header.size() % 8 != 0) header += ' ';

  out.clear();
  out.reserve(8 + header.size() + static_cast<std::size_t>(offset));
  const std::uint64_t n = header.size();
  for (int b = 0; b < 8; ++b) out += char((n >> (8 * b)) & 0xff);
  out += header;
  for (const TensorToSave& t : tensors) {
    for (const double v : t.values) {
      if (t.dtype == TensorDType::F32) {
        const float f = static_cast<float>(v);
        std::uint32_t bits;
        std::memcpy(&bits, &f, sizeof bits);
        for (int b = 0; b < 4; ++b) out += char((bits >> (8 * b)) & 0xff);
      } else {
        std::uint64_t bits;
        std::memcpy(&bits, &v, sizeof bits);
        for (int b = 0; b < 8; ++b) out += char((bits >> (8 * b)) & 0xff);
      }
    }
  }
  return true;
}

inline bool save_safetensors(
    const std::string& path, const std::vector<TensorToSave>& tensors, std::string* error,
    const std::vector<std::pair<std::string, std::string>>& metadata = {}) {
  std::string bytes;
  std::string why;
  if (!safetensors_bytes(tensors, metadata, bytes, &why)) {
    return detail::safetensors_fail(error, path + ": cannot save: " + why);
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out.is_open()) return detail::safetensors_fail(error, path + ": cannot open for writing");
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) return detail::safetensors_fail(error, path + ": write failed");
  return true;
}

}  // namespace phasesync
