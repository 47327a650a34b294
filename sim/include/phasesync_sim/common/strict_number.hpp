// Strict text-to-number conversion for the command line and the files phasesync-sim reads back
// (trials.csv, curves.csv): the whole text must be the number. No leading '+' or whitespace, no
// trailing characters ("1.5garbage", "1/2x"), no wrap-around ("-1" for an unsigned, 2^64 for a
// 64-bit one), and reals finite ("inf", "nan" refused). Every option that takes a number is
// declared through add_number_option(), which also checks a closed range and names the option
// and the range in its message:
//   --seed: expected an integer in [0, 18446744073709551615], got '-1'
#pragma once

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>

namespace phasesync_sim {

// True when `text` is exactly one number of type T (integers: decimal digits with an optional '-'
// for signed T; reals: std::from_chars' general format, finite).
template <typename T>
bool parse_number(std::string_view text, T& out) {
  static_assert(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>, "a number type");
  if (text.empty() || text.front() == '+' || text.front() == ' ') return false;
  T v{};
  const char* end = text.data() + text.size();
  const std::from_chars_result r = std::from_chars(text.data(), end, v);
  if (r.ec != std::errc() || r.ptr != end) return false;
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(v)) return false;
  }
  out = v;
  return true;
}

template <typename T>
std::string number_text(T v) {
  if constexpr (std::is_floating_point_v<T>) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
  } else {
    return std::to_string(v);
  }
}

// "an integer in [lo, hi]" / "a number in [lo, hi]".
template <typename T>
std::string range_text(T lo, T hi) {
  return std::string(std::is_integral_v<T> ? "an integer" : "a number") + " in [" +
         number_text(lo) + ", " + number_text(hi) + "]";
}

// The number in `text`, or std::runtime_error("<where>: expected <range>, got '<text>'").
template <typename T>
T number_in_range(std::string_view text, T lo, T hi, const std::string& where) {
  T v{};
  if (!parse_number(text, v) || v < lo || v > hi) {
    throw std::runtime_error(where + ": expected " + range_text(lo, hi) + ", got '" +
                             std::string(text.substr(0, 64)) + "'");
  }
  return v;
}

namespace detail {
template <typename T>
struct OptionalValue {
  using type = T;
};
template <typename T>
struct OptionalValue<std::optional<T>> {
  using type = T;
};
}  // namespace detail

// Declares `name` as a number option bound to `target` (T or std::optional<T>), accepted only in
// [lo, hi]; a bad value is a CLI::ValidationError naming the option and the range. Its --help
// line shows the placeholder INT or NUMBER and, for a plain T, the default.
template <typename Target, typename T = typename detail::OptionalValue<Target>::type>
CLI::Option* add_number_option(CLI::App& app, const std::string& name, Target& target, T lo, T hi,
                               std::string help) {
  help += " (" + range_text(lo, hi) + ")";
  CLI::Option* opt = app.add_option_function<std::string>(
      name,
      [&target, lo, hi, name](const std::string& text) {
        T v{};
        if (!parse_number(std::string_view(text), v) || v < lo || v > hi) {
          throw CLI::ValidationError(
              name, "expected " + range_text(lo, hi) + ", got '" + text.substr(0, 64) + "'");
        }
        target = v;
      },
      help);
  // A typed placeholder in --help instead of CLI11's TEXT; callers name the unit where there is
  // one (->type_name("SECONDS")).
  opt->type_name(std::is_integral_v<T> ? "INT" : "NUMBER");
  if constexpr (std::is_same_v<Target, T>) opt->default_str(number_text(target));
  return opt;
}

// --shard K/N: two integers 1 <= K <= N <= 100000, nothing else.
void parse_shard(const std::string& text, int& index, int& count);

}  // namespace phasesync_sim
