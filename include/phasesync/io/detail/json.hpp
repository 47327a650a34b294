// A small, strict JSON reader and string writer: the subset a safetensors header needs
// (io/safetensors.hpp, which documents the limits), plus general numbers so the tests can read
// their expected-value files with it. Not real-time: it allocates. Builds with -fno-exceptions
// -fno-rtti (numbers via std::from_chars).
#pragma once

#include <charconv>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <set>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace phasesync::detail {

inline constexpr int kJsonMaxDepth = 8;

struct JsonValue {
  enum class Kind { Object, Array, String, Number };
  Kind kind = Kind::Object;
  std::string text;               // String: the decoded string; Number: the lexeme as written
  std::vector<std::string> keys;  // Object keys, in file order (values in `items`)
  std::vector<JsonValue> items;   // Object values or Array elements
  std::size_t offset = 0;         // byte offset of the value in the parsed text

  const JsonValue* get(std::string_view key) const {
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] == key) return &items[i];
    }
    return nullptr;
  }
  // An integer lexeme (optional '-', digits, no fraction or exponent) that fits the type.
  bool as_uint64(std::uint64_t& v) const {
    if (kind != Kind::Number || text.empty() || text[0] == '-') return false;
    const char* end = text.data() + text.size();
    const auto r = std::from_chars(text.data(), end, v);
    return r.ec == std::errc() && r.ptr == end;
  }
  template <typename T>
  bool as_real(T& v) const {
    if (kind != Kind::Number) return false;
    const char* end = text.data() + text.size();
    const auto r = std::from_chars(text.data(), end, v);
    return r.ec == std::errc() && r.ptr == end;
  }
};

inline const char* json_kind_name(JsonValue::Kind k) {
  switch (k) {
    case JsonValue::Kind::Object:
      return "an object";
    case JsonValue::Kind::Array:
      return "an array";
    case JsonValue::Kind::String:
      return "a string";
    case JsonValue::Kind::Number:
      return "a number";
  }
  return "a value";
}

class JsonParser {
 public:
  // max_container_items bounds every array and object below the top-level value, so the tree a
  // member builds stays small however long the text is.
  explicit JsonParser(std::string_view text,
                      std::size_t max_container_items = std::numeric_limits<std::size_t>::max())
      : s_(text), max_items_(max_container_items) {}

  // Streaming over a top-level object, one member at a time (the caller keeps what it needs and
  // drops the member's tree): begin_object(), then next_member() until `done`, then finish().
  // Duplicate top-level keys are the caller's to detect (it knows what it keeps).
  bool begin_object(std::string& error) {
    skip_ws();
    if (!expect('{')) {
      error = error_;
      return false;
    }
    first_member_ = true;
    return true;
  }
  bool next_member(std::string& key, std::size_t& key_offset, JsonValue& value, bool& done,
                   std::string& error) {
    done = false;
    if (!member(key, key_offset, value, done)) {
      error = error_;
      return false;
    }
    return true;
  }
  bool finish(std::string& error) {
    skip_ws();
    if (pos_ != s_.size()) {
      fail("unexpected '" + printable(s_[pos_]) + "' after the end of the JSON value");
      error = error_;
      return false;
    }
    return true;
  }
  // Reports a caller's finding at a byte offset in the parser's format ("byte <offset>: ...").
  static std::string at(std::size_t offset, const std::string& reason) {
    return "byte " + std::to_string(offset) + ": " + reason;
  }

  // Parses the whole text as one value followed only by whitespace. On failure `error` holds
  // "byte <offset>: <reason>".
  bool parse(JsonValue& out, std::string& error) {
    skip_ws();
    if (!value(out, 1)) {
      error = error_;
      return false;
    }
    return finish(error);
  }

 private:
  static std::string printable(char c) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7f) return std::string(1, c);
    static const char* hex = "0123456789abcdef";
    return std::string("\\x") + hex[u >> 4] + hex[u & 15];
  }
  bool fail(const std::string& reason) {
    if (error_.empty()) error_ = "byte " + std::to_string(pos_) + ": " + reason;
    return false;
  }
  void skip_ws() {
    while (pos_ < s_.size() &&
           (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n' || s_[pos_] == '\r')) {
      ++pos_;
    }
  }
  bool expect(char c) {
    if (pos_ < s_.size() && s_[pos_] == c) {
      ++pos_;
      return true;
    }
    if (pos_ >= s_.size()) return fail(std::string("expected '") + c + "', found end of text");
    return fail(std::string("expected '") + c + "', found '" + printable(s_[pos_]) + "'");
  }

  bool value(JsonValue& v, int depth) {
    v = JsonValue{};
    if (pos_ >= s_.size()) return fail("expected a value, found end of text");
    v.offset = pos_;
    const char c = s_[pos_];
    if (c == '{' || c == '[') {
      if (depth > kJsonMaxDepth) {
        return fail("nesting deeper than " + std::to_string(kJsonMaxDepth) + " levels");
      }
      return container(v, depth);
    }
    if (c == '"') {
      v.kind = JsonValue::Kind::String;
      return string(v.text);
    }
    if (c == '-' || (c >= '0' && c <= '9')) return number(v);
    return fail("unsupported JSON value starting with '" + printable(c) +
                "' (expected an object, array, string or number)");
  }

  // Objects and arrays share one loop: elements separated by ',' up to the closing bracket; an
  // object's elements are "key": value pairs with unique keys.
  bool container(JsonValue& v, int depth) {
    const bool is_object = s_[pos_] == '{';
    const char close = is_object ? '}' : ']';
    v.kind = is_object ? JsonValue::Kind::Object : JsonValue::Kind::Array;
    ++pos_;
    skip_ws();
    if (pos_ < s_.size() && s_[pos_] == close) {
      ++pos_;
      return true;
    }
    std::set<std::string> seen;
    for (;;) {
      skip_ws();
      if (is_object) {
        if (pos_ >= s_.size()) return fail("expected an object key, found end of text");
        if (s_[pos_] != '"') {
          return fail("expected an object key in double quotes, found '" + printable(s_[pos_]) +
                      "'");
        }
        const std::size_t key_pos = pos_;
        std::string key;
        if (!string(key)) return false;
        if (!seen.insert(key).second) {
          pos_ = key_pos;
          return fail("duplicate key '" + key + "'");
        }
        skip_ws();
        if (!expect(':')) return false;
        skip_ws();
        v.keys.push_back(std::move(key));
      }
      if (v.items.size() >= max_items_) {
        return fail(std::string("more than ") + std::to_string(max_items_) + " entries in " +
                    (is_object ? "an object" : "an array"));
      }
      v.items.emplace_back();
      if (!value(v.items.back(), depth + 1)) return false;
      skip_ws();
      if (pos_ < s_.size() && s_[pos_] == ',') {
        ++pos_;
        continue;
      }
      return expect(close);
    }
  }

  bool hex4(unsigned& cp) {
    if (s_.size() - pos_ < 4) return fail("truncated \\u escape");
    cp = 0;
    for (int i = 0; i < 4; ++i) {
      const char h = s_[pos_++];
      cp <<= 4;
      if (h >= '0' && h <= '9') {
        cp |= unsigned(h - '0');
      } else if (h >= 'a' && h <= 'f') {
        cp |= unsigned(h - 'a' + 10);
      } else if (h >= 'A' && h <= 'F') {
        cp |= unsigned(h - 'A' + 10);
      } else {
        --pos_;
        return fail("invalid hex digit '" + printable(h) + "' in \\u escape");
      }
    }
    return true;
  }

  static void append_utf8(std::string& out, unsigned cp) {
    if (cp < 0x80) {
      out += char(cp);
    } else if (cp < 0x800) {
      out += char(0xc0 | (cp >> 6));
      out += char(0x80 | (cp & 0x3f));
    } else if (cp < 0x10000) {
      out += char(0xe0 | (cp >> 12));
      out += char(0x80 | ((cp >> 6) & 0x3f));
      out += char(0x80 | (cp & 0x3f));
    } else {
      out += char(0xf0 | (cp >> 18));
      out += char(0x80 | ((cp >> 12) & 0x3f));
      out += char(0x80 | ((cp >> 6) & 0x3f));
      out += char(0x80 | (cp & 0x3f));
    }
  }

  bool string(std::string& out) {
    ++pos_;  // opening quote
    for (;;) {
      if (pos_ >= s_.size()) return fail("unterminated string");
      const char c = s_[pos_];
      if (c == '"') {
        ++pos_;
        return true;
      }
      if (static_cast<unsigned char>(c) < 0x20) {
        return fail("control character " + printable(c) + " inside a string");
      }
      if (c != '\\') {
        out += c;
        ++pos_;
        continue;
      }
      ++pos_;
      if (pos_ >= s_.size()) return fail("unterminated escape in string");
      const char e = s_[pos_++];
      switch (e) {
        case '"':
        case '\\':
        case '/':
          out += e;
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          unsigned cp = 0;
          if (!hex4(cp)) return false;
          if (cp >= 0xdc00 && cp <= 0xdfff) return fail("unpaired low surrogate in \\u escape");
          if (cp >= 0xd800 && cp <= 0xdbff) {
            if (s_.size() - pos_ < 2 || s_[pos_] != '\\' || s_[pos_ + 1] != 'u') {
              return fail("high surrogate not followed by a \\u low surrogate");
            }
            pos_ += 2;
            unsigned lo = 0;
            if (!hex4(lo)) return false;
            if (lo < 0xdc00 || lo > 0xdfff) return fail("invalid low surrogate in \\u escape");
            cp = 0x10000 + ((cp - 0xd800) << 10) + (lo - 0xdc00);
          }
          append_utf8(out, cp);
          break;
        }
        default:
          --pos_;
          return fail("invalid escape '\\" + printable(e) + "' in string");
      }
    }
  }

  // JSON number grammar: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?
  bool number(JsonValue& v) {
    v.kind = JsonValue::Kind::Number;
    const std::size_t start = pos_;
    auto digit = [&] { return pos_ < s_.size() && s_[pos_] >= '0' && s_[pos_] <= '9'; };
    if (s_[pos_] == '-') ++pos_;
    if (!digit()) return fail("expected a digit in number");
    if (s_[pos_] == '0') {
      ++pos_;
      if (digit()) return fail("leading zero in number");
    } else {
      while (digit()) ++pos_;
    }
    if (pos_ < s_.size() && s_[pos_] == '.') {
      ++pos_;
      if (!digit()) return fail("expected a digit after the decimal point");
      while (digit()) ++pos_;
    }
    if (pos_ < s_.size() && (s_[pos_] == 'e' || s_[pos_] == 'E')) {
      ++pos_;
      if (pos_ < s_.size() && (s_[pos_] == '+' || s_[pos_] == '-')) ++pos_;
      if (!digit()) return fail("expected a digit in the exponent");
      while (digit()) ++pos_;
    }
    if (pos_ - start > 64) return fail("number longer than 64 characters");
    v.text.assign(s_.substr(start, pos_ - start));
    return true;
  }

  bool member(std::string& key, std::size_t& key_offset, JsonValue& out, bool& done) {
    skip_ws();
    if (first_member_) {
      first_member_ = false;
      if (pos_ < s_.size() && s_[pos_] == '}') {
        ++pos_;
        done = true;
        return true;
      }
    } else {
      if (pos_ < s_.size() && s_[pos_] == '}') {
        ++pos_;
        done = true;
        return true;
      }
      if (!expect(',')) return false;
      skip_ws();
    }
    if (pos_ >= s_.size()) return fail("expected an object key, found end of text");
    if (s_[pos_] != '"') {
      return fail("expected an object key in double quotes, found '" + printable(s_[pos_]) + "'");
    }
    key_offset = pos_;
    key.clear();
    if (!string(key)) return false;
    skip_ws();
    if (!expect(':')) return false;
    skip_ws();
    return value(out, 2);
  }

  std::string_view s_;
  std::size_t pos_ = 0;
  std::string error_;
  std::size_t max_items_ = std::numeric_limits<std::size_t>::max();
  bool first_member_ = true;
};

// Parses `text` as one JSON value; on failure `error` is "byte <offset>: <reason>".
inline bool parse_json(std::string_view text, JsonValue& out, std::string& error) {
  return JsonParser(text).parse(out, error);
}

inline void append_json_string(std::string& out, std::string_view s) {
  out += '"';
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20) {
      static const char* hex = "0123456789abcdef";
      out += "\\u00";
      out += hex[u >> 4];
      out += hex[u & 15];
    } else {
      out += c;
    }
  }
  out += '"';
}

}  // namespace phasesync::detail
