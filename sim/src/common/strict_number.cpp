#include "phasesync_sim/common/strict_number.hpp"

namespace phasesync_sim {

void parse_shard(const std::string& text, int& index, int& count) {
  constexpr int kMaxShards = 100000;
  const std::size_t slash = text.find('/');
  int k = 0, n = 0;
  if (slash == std::string::npos || !parse_number(std::string_view(text).substr(0, slash), k) ||
      !parse_number(std::string_view(text).substr(slash + 1), n) || n < 1 || n > kMaxShards ||
      k < 1 || k > n) {
    throw CLI::ValidationError(
        "--shard", "expected K/N with integers 1 <= K <= N <= " + std::to_string(kMaxShards) +
                       ", got '" + text.substr(0, 64) + "'");
  }
  index = k;
  count = n;
}

}  // namespace phasesync_sim
