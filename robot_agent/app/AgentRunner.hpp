#pragma once
// punctual-agent's input loop: the agent stream from stdin or from connections on a UNIX
// socket, until end of input (stdin) or SIGINT/SIGTERM.

#include <functional>
#include <string>

#include <punctual/agent/StreamProtocol.hpp>

namespace punctual {

/// Where the stream comes from.
struct AgentInput {
  std::string socket_path;  ///< empty: stdin; else a UNIX stream socket to listen on
};

/// Longest stream line taken, bytes (robot_agent/README.md); a longer one is rejected whole.
inline constexpr std::size_t kMaxLineBytes = 1u << 20;

/// Splits a byte stream into lines ('\n'; a trailing '\r' is dropped), in time linear in
/// the bytes fed, keeping at most `max_line_bytes` of a line.
class LineSplitter {
 public:
  /// @param max_line_bytes longest line delivered; a longer one is dropped and reported
  explicit LineSplitter(std::size_t max_line_bytes = kMaxLineBytes) : max_(max_line_bytes) {}
  /// Appends bytes; calls `on_line` for each complete line and `on_overlong` (with its
  /// length in bytes) for each line longer than the limit.
  void feed(const char* data, std::size_t size, const std::function<void(const std::string&)>& on_line,
            const std::function<void(std::size_t)>& on_overlong = {});
  /// Delivers a last line without '\n', if any.
  void finish(const std::function<void(const std::string&)>& on_line,
              const std::function<void(std::size_t)>& on_overlong = {});

 private:
  void deliver(const std::function<void(const std::string&)>& on_line,
               const std::function<void(std::size_t)>& on_overlong);

  std::size_t max_;
  std::string pending_;
  bool overlong_ = false;
  std::size_t dropped_ = 0;  ///< bytes of the over-long line so far
};

/// Why the input loop returned.
enum class InputEnd { EndOfInput, StopSignal };

/// Reads the input and applies each line to `stream`. Blocks SIGINT and SIGTERM in the
/// calling thread (call before starting other threads so they inherit the mask) and
/// returns when one arrives, or at the end of stdin. Throws std::runtime_error when the
/// socket cannot be set up.
InputEnd run_agent_input(const AgentInput& input, StreamAgent& stream);

/// Blocks SIGINT and SIGTERM in the calling thread (and the threads it starts later).
void block_stop_signals();

}  // namespace punctual
