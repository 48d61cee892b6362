#pragma once
// The engine's log: every string argument goes through printable(), so that an id or a
// value from the wire or the store can neither forge a log entry, split a line nor send
// escape sequences to a terminal. Call sites stay spdlog's: log_->warn("... {}", id).

#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <punctual/core/Printable.hpp>

namespace punctual::engine_detail {

/// What an argument of type T is formatted as: text escaped, anything else as is.
template <typename T>
using Escaped = std::conditional_t<std::is_convertible_v<const std::decay_t<T>&, std::string_view>,
                                   std::string, std::decay_t<T>>;

template <typename T>
decltype(auto) escaped(const T& value) {
  if constexpr (std::is_convertible_v<const T&, std::string_view>) {
    return printable(std::string_view(value));
  } else {
    return (value);
  }
}

/// An spdlog logger whose string arguments are escaped (the format string is ours).
class Log {
 public:
  explicit Log(std::shared_ptr<spdlog::logger> logger) : logger_(std::move(logger)) {}

  /// The logger itself, for code that formats its own lines.
  spdlog::logger& raw() { return *logger_; }

  template <typename... Args>
  void debug(fmt::format_string<Escaped<Args>...> format, const Args&... args) {
    log(spdlog::level::debug, format, args...);
  }
  template <typename... Args>
  void info(fmt::format_string<Escaped<Args>...> format, const Args&... args) {
    log(spdlog::level::info, format, args...);
  }
  template <typename... Args>
  void warn(fmt::format_string<Escaped<Args>...> format, const Args&... args) {
    log(spdlog::level::warn, format, args...);
  }
  template <typename... Args>
  void error(fmt::format_string<Escaped<Args>...> format, const Args&... args) {
    log(spdlog::level::err, format, args...);
  }

 private:
  template <typename Format, typename... Args>
  void log(spdlog::level::level_enum level, const Format& format, const Args&... args) {
    if (!logger_->should_log(level)) return;
    logger_->log(level, "{}",
                 fmt::format(fmt::runtime(fmt::string_view(format)), escaped(args)...));
  }

  std::shared_ptr<spdlog::logger> logger_;
};

}  // namespace punctual::engine_detail
