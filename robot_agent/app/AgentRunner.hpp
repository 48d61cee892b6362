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

/// Splits a byte stream into lines ('\n'; a trailing '\r' is dropped).
class LineSplitter {
 public:
  /// Appends bytes; calls `on_line` for each complete line.
  void feed(const char* data, std::size_t size, const std::function<void(const std::string&)>& on_line);
  /// Delivers a last line without '\n', if any.
  void finish(const std::function<void(const std::string&)>& on_line);

 private:
  std::string pending_;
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
