#include <punctual/dashboard/Sse.hpp>

#include <limits>

namespace punctual::dashboard {

std::string sse_event(std::uint64_t id, const std::string& type, const std::string& data) {
  std::string out;
  out.reserve(data.size() + type.size() + 40);
  out += "id: ";
  out += std::to_string(id);
  out += "\nevent: ";
  for (char c : type) {
    if (c != '\n' && c != '\r') out += c;
  }
  out += "\ndata: ";
  for (std::size_t i = 0; i < data.size(); ++i) {
    const char c = data[i];
    if (c == '\r' || c == '\n') {
      if (c == '\r' && i + 1 < data.size() && data[i + 1] == '\n') ++i;
      out += "\ndata: ";
    } else {
      out += c;
    }
  }
  out += "\n\n";
  return out;
}

std::string sse_comment(const std::string& text) {
  const std::size_t end = text.find_first_of("\r\n");
  return ": " + text.substr(0, end) + "\n\n";
}

std::string sse_retry(unsigned milliseconds) {
  return "retry: " + std::to_string(milliseconds) + "\n\n";
}

std::optional<std::uint64_t> parse_last_event_id(const std::string& header) {
  std::size_t b = 0;
  std::size_t e = header.size();
  while (b < e && header[b] == ' ') ++b;
  while (e > b && header[e - 1] == ' ') --e;
  if (b == e) return std::nullopt;
  std::uint64_t value = 0;
  constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();
  for (std::size_t i = b; i < e; ++i) {
    const char c = header[i];
    if (c < '0' || c > '9') return std::nullopt;
    const auto digit = static_cast<std::uint64_t>(c - '0');
    if (value > (kMax - digit) / 10) return std::nullopt;
    value = value * 10 + digit;
  }
  return value;
}

}  // namespace punctual::dashboard
